"""The rollout's records of the simulated world (the truth, not what the controller measures):
poses, every contact's gap from the sim's geometry, the fixed contacts' slip, the contact forces."""

import numpy as np


def _frame(d, bid):
    """origin and (cos, sin) of a body's planar frame"""
    if bid < 0:
        return 0.0, 0.0, 1.0, 0.0
    X = d.xmat[bid]
    return float(d.xpos[bid, 0]), float(d.xpos[bid, 2]), float(X[0]), float(X[6])


class Recorder:
    """Records of one rollout on the true model (a Model) with MjData d; qadr/vadr: the object's
    then the arm's qpos and qvel addresses."""

    def __init__(self, model, d, qadr_o, vadr_o, qadr_r, vadr_r):
        import mujoco

        M, G = model.model, model.geometry
        self.M, self.d = M, d
        self.qadr_o, self.vadr_o, self.qadr_r, self.vadr_r = qadr_o, vadr_o, qadr_r, vadr_r
        self.names = [c["name"] for c in model.contacts]
        self.t, self.q, self.v, self.ref, self.tau = [], [], [], [], []
        self.gaps = {n: [] for n in self.names}
        self.slips = {c["name"]: [] for c in model.contacts if c["mode"] == "fixed"}
        self.fn = {n: [] for n in self.names}
        self.ft = {n: [] for n in self.names}
        self.pair_id = -np.ones((M.ngeom, M.ngeom), dtype=int)  # geom pair -> scene contact index
        for i, c in enumerate(model.contacts):
            self.pair_id[c["g1"], c["g2"]] = self.pair_id[c["g2"], c["g1"]] = i
        self.f6 = np.zeros(6)
        obj_bid = mujoco.mj_name2id(M, mujoco.mjtObj.mjOBJ_BODY, "object")
        # per contact, the bodies and body-frame vectors of its edge and point
        last_body = {}
        for c in model.contacts:
            if c["point_body"] not in ("object", "environment"):
                last_body[c["point_body"]] = int(M.geom_bodyid[c["g1"]])
        self.bid_of = dict(last_body, environment=-1, object=obj_bid)
        self.prep = []
        for c in model.contacts:
            e = G.edges[(c["edge_body"], c["edge"])]
            pts = {"object": G.obj_points, "environment": G.env_points}.get(c["point_body"]) or G.arm_points[
                c["point_body"]
            ]
            self.prep.append(
                (
                    c["name"],
                    self.bid_of[c["edge_body"]],
                    float(e["normal"][0]),
                    float(e["normal"][1]),
                    float(e["a"][0]),
                    float(e["a"][1]),
                    float(c["rounded"]),
                    c["g1"],
                    self.bid_of[c["point_body"]],
                    float(pts[c["point"]][0]),
                    float(pts[c["point"]][1]),
                    c["mode"] == "fixed",
                    c.get("slip_ref"),
                )
            )

    def record(self, q_ref, plan_time):
        """one record of the state now, with the command in force (its position reference and
        plan time)"""
        d = self.d
        self.t.append(d.time)
        self.q.append(np.concatenate([d.qpos[self.qadr_o], d.qpos[self.qadr_r]]))
        self.v.append(np.concatenate([d.qvel[self.vadr_o], d.qvel[self.vadr_r]]))
        self._gaps_slips()
        self._forces()
        self.ref.append(q_ref.copy())
        self.tau.append(plan_time)

    def _gaps_slips(self):
        d = self.d
        for name, eb, nx, ny, ax, ay, rad, g1, pb, px, py, fixed, sref in self.prep:
            # gap from the geometry of the sim's poses (planar, exact for these shapes)
            ox, oy, co, si = _frame(d, eb)
            wnx, wny = co * nx - si * ny, si * nx + co * ny
            eax, eay = ox + co * ax - si * ay, oy + si * ax + co * ay
            qx, qy, qc, qs = _frame(d, pb)
            ptx, pty = qx + qc * px - qs * py, qy + qs * px + qc * py  # the planner's point
            if rad > 0:
                gx, gy = float(d.geom_xpos[g1, 0]), float(d.geom_xpos[g1, 2])
                self.gaps[name].append(wnx * (gx - eax) + wny * (gy - eay) - rad)
            else:
                self.gaps[name].append(wnx * (ptx - eax) + wny * (pty - eay))
            if fixed:
                # the planner's point (not the capsule's centre, which rolls
                # r * (relative rotation) along the face) against the edge's at-point
                dx, dy = ptx - ox, pty - oy
                lx, ly = co * dx + si * dy, -si * dx + co * dy
                self.slips[name].append(-ny * (lx - sref[0]) + nx * (ly - sref[1]))

    def _forces(self):
        """contact forces: the sum over a pair's contacts, in the world, split along the first
        contact's normal"""
        import mujoco

        M, d = self.M, self.d
        nc = d.ncon
        if nc:
            con = d.contact
            gid = con.geom[:nc]
            frames = con.frame[:nc].reshape(nc, 3, 3)
            f3 = np.zeros((nc, 3))
            for i in range(nc):
                mujoco.mj_contactForce(M, d, i, self.f6)
                f3[i] = self.f6[:3]
            fworld = np.einsum("kij,ki->kj", frames, f3)
        for ci, n in enumerate(self.names):
            sel = np.nonzero(self.pair_id[gid[:, 0], gid[:, 1]] == ci)[0] if nc else ()
            if len(sel) == 0:
                self.fn[n].append(0.0)
                self.ft[n].append(0.0)
                continue
            nrm = frames[sel[0], 0]
            F = fworld[sel].sum(axis=0)
            f_n = float(F @ nrm)
            self.fn[n].append(f_n)
            self.ft[n].append(float(np.linalg.norm(F - f_n * nrm)))
