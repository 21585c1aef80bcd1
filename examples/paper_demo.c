/*
 * The paper's example (Srinivasa, Erdmann, Mason, Sec. VI) with the generated
 * controller code: the start intervals of theta'' at rest for the two cases,
 * and the critical start angle theta_crit computed twice: where the at-rest
 * upper bound changes sign, and from the geometry (where the edge e+ of C's
 * friction cone passes through A).
 */
#include <math.h>
#include <stdio.h>

#include "paper_pr.h"

enum { CONTACT_A = 0, CONTACT_B = 1, CONTACT_C = 2 }; /* scene order */

static void print_set(int status, const paper_pr_interval *iv, int n)
{
    int i;
    if (status == PAPER_PR_INFEASIBLE) {
        printf("%-28s", "empty");
        return;
    }
    if (status != PAPER_PR_OK) {
        printf("status %-21d", status);
        return;
    }
    for (i = 0; i < n; ++i) {
        printf("[%7.3f, %7.3f]%s", iv[i].lo, iv[i].hi, i + 1 < n ? " U " : "");
    }
    printf("%*s", n == 1 ? 10 : 0, "");
}

/* upper bound at rest in paper mode; -inf when empty, NaN on another status */
static double upper_at_rest(const paper_pr_params *p, double th)
{
    paper_pr_interval iv[PAPER_PR_MAX_INTERVALS];
    int n, st = paper_pr_bounds(p, PAPER_PR_MODE_PAPER, th, 0.0, iv, &n);
    if (st == PAPER_PR_INFEASIBLE) {
        return -HUGE_VAL;
    }
    return st == PAPER_PR_OK ? iv[n - 1].hi : NAN;
}

/* signed distance of A from the line through C along C's edge e+ */
static double edge_miss(const paper_pr_params *p, double th)
{
    double pos[PAPER_PR_NCONTACT][2], nrm[PAPER_PR_NCONTACT][2], e[2], t[2], a[2];
    if (paper_pr_contacts(p, th, pos, nrm) != PAPER_PR_OK) {
        return NAN;
    }
    t[0] = -nrm[CONTACT_C][1];
    t[1] = nrm[CONTACT_C][0];
    e[0] = nrm[CONTACT_C][0] * cos(p->alpha) + t[0] * sin(p->alpha);
    e[1] = nrm[CONTACT_C][1] * cos(p->alpha) + t[1] * sin(p->alpha);
    a[0] = pos[CONTACT_A][0] - pos[CONTACT_C][0];
    a[1] = pos[CONTACT_A][1] - pos[CONTACT_C][1];
    return a[0] * e[1] - a[1] * e[0];
}

/* first s in [lo, hi] (on a grid of n) where f changes sign, refined by bisection */
static int first_change(double (*f)(const paper_pr_params *, double), const paper_pr_params *p,
    double lo, double hi, int n, double *root)
{
    int i, k;
    double a = lo, fa = f(p, a);
    for (i = 1; i <= n; ++i) {
        double b = lo + (hi - lo) * i / n, fb = f(p, b);
        if (fa == fa && fb == fb && (fa > 0) != (fb > 0)) {
            for (k = 0; k < 200 && b - a > 1e-15; ++k) {
                double m = 0.5 * (a + b), fm = f(p, m);
                if ((fm > 0) == (fa > 0)) {
                    a = m;
                } else {
                    b = m;
                }
            }
            *root = 0.5 * (a + b);
            return 1;
        }
        a = b;
        fa = fb;
    }
    return 0;
}

int main(void)
{
    static const double h_over_l[] = { 1.0, 0.95, 0.9, 0.85, 0.8, 0.75, 0.3 };
    paper_pr_params p;
    double start[2], goal[2], s_min, s_max, worst = 0.0;
    int c, mode, i;

    (void)paper_pr_default_params(&p);
    printf("Paper example (Sec. VI): block on a step pushed by a PR arm\n");
    printf("defaults: w = %g, l = %g, d = %g, alpha = %g, Theta = %g (values the paper does not publish)\n\n",
        p.w, p.l, p.d, p.alpha, p.Theta);
    printf("Start intervals of theta'' at rest\n");
    printf("  %-34s %-30s %s\n", "case", "paper mode", "consistent mode");
    for (c = 0; c < PAPER_PR_NCASES; ++c) {
        char label[64];
        (void)paper_pr_case(c, &p, start, goal);
        (void)snprintf(label, sizeof label, "%s: h = %.2f l, theta_s = %.4f", c == 0 ? "fig3" : "fig4",
            p.h / p.l, start[0]);
        printf("  %-34s ", label);
        for (mode = 0; mode < 2; ++mode) {
            paper_pr_interval iv[PAPER_PR_MAX_INTERVALS];
            int n, st = paper_pr_bounds(&p, mode, start[0], start[1], iv, &n);
            print_set(st, iv, n);
            printf(mode == 0 ? "   " : "\n");
        }
    }
    printf("  the paper: fig3 [-20, 20], fig4 [-20, -10.83]\n\n");

    printf("Critical start angle theta_crit (Sec. VI-C), computed twice\n");
    printf("  %-6s %-22s %-22s %s\n", "h/l", "at-rest bound sign", "edge e+ of C through A", "difference");
    for (i = 0; i < (int)(sizeof h_over_l / sizeof h_over_l[0]); ++i) {
        double tb, tg;
        int fb, fg;
        (void)paper_pr_default_params(&p);
        p.h = h_over_l[i] * p.l;
        (void)paper_pr_range(&p, &s_min, &s_max);
        fb = first_change(upper_at_rest, &p, s_min + 1e-9, s_max, 4000, &tb);
        fg = first_change(edge_miss, &p, s_min + 1e-9, s_max, 4000, &tg);
        printf("  %-6.2f ", h_over_l[i]);
        if (fb) {
            printf("%-22.12f ", tb);
        } else {
            printf("%-22s ", "none (forward at rest)");
        }
        if (fg) {
            printf("%-22.12f ", tg);
        } else {
            printf("%-22s ", "none");
        }
        if (fb && fg) {
            printf("%.1e\n", fabs(tb - tg));
            if (fabs(tb - tg) > worst) {
                worst = fabs(tb - tg);
            }
        } else {
            printf("-\n");
        }
    }
    printf("  largest difference %.1e; lowering C (smaller h) raises theta_crit.\n", worst);
    return 0;
}
