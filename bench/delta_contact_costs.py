"""What a friction margin at the fingertip C alone costs (margin_delta_C; docs/c-interface.md, "Margins").

    .venv/bin/python bench/delta_contact_costs.py

paper_pr's fig3 and fig4, both modes, cc_plan with dt = 1e-3 through the Python API
(api.load of generated/paper_pr): the plan's duration (s) for margin_delta_C in
DELTAS, uncapped and with margin_fmax = 100 N; the status name where there is no plan.
Prints a Markdown table.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import cload  # noqa: E402
from contactgen.api import api  # noqa: E402

DELTAS = (0.0, 0.005, 0.01, 0.05, 0.1)
CAPS = (0.0, 100.0)


def main():
    sc = api.load(ROOT / "generated" / "paper_pr", cache_dir=cload.BUILD)
    head = [f"delta_C {d:g}" + (f", {f:g} N" if f else "") for f in CAPS for d in DELTAS]
    print("| case, mode | " + " | ".join(head) + " |")
    print("|---" * (len(head) + 1) + "|")
    for ci in range(min(sc.ncases, 2)):
        c = sc.case(ci)
        for mode in ("paper", "consistent"):
            row = []
            for fmax in CAPS:
                for dc in DELTAS:
                    d = dict(sc.param_dict(c.params), margin_delta_C=dc, margin_fmax=fmax)
                    pl = sc.plan(c.start, c.goal, dt=1e-3, mode=mode, params=sc.params(**d), check=False)
                    row.append(f"{pl.duration:.4f}" if pl.ok else pl.status_name)
            print(f"| {('fig3', 'fig4')[ci]} {mode} | " + " | ".join(row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
