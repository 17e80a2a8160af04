/* vesiflow workbench: equilibrium, the shapes at rest of a reduced volume or an
 * aspect ratio, kept for table equilibria. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "args.h"
#include "diagnostics.h"
#include "physics.h"
#include "physics_commands.h"
#include "scene.h"
#include "session.h"

/* The smallest v the prolate branch is resolved at with the default options: below it
 * the equilibrium would need more harmonics than it allows (docs/performance.md,
 * accurate by default). */
#define PROLATE_REACH 0.1

int cmd_equilibrium(vf_session *s, vf_scene *scene, vf_args *a) {
  vf_physics *p = physics_for(s, scene);
  if (!p) return cli_error(s, "out of memory");
  double v = 0.0, aspect = 0.0, tol = 1e-10;
  const char *branch_name = NULL;
  int rv = arg_double_range(s, a, "v", 0.0, 1, 1.0, 0, "reduced volume", &v);
  int ra = arg_double_range(s, a, "aspect", 1.0, 1, 1e3, 0, "aspect ratio L0/R0", &aspect);
  int rt = arg_double_range(s, a, "tol", 0.0, 1, 1e-2, 0, "energy tolerance", &tol);
  for (int i = 0; i < a->argc; ++i)
    if (a->argv[i].key && strcmp(a->argv[i].key, "branch") == 0) {
      branch_name = a->argv[i].value;
      a->argv[i].used = 1;
    }
  if (rv < 0 || ra < 0 || rt < 0 || arg_finish(s, a) < 0) return CMD_ERROR;
  if (rv == 0 && ra == 0) return cli_error(s, "missing v=X (reduced volume) or aspect=Y (L0/R0)");
  if (rv && ra) return cli_error(s, "give either v=X or aspect=Y, not both");
  int branch = VF_BRANCH_PROLATE;
  if (branch_name && vf_equilibrium_branch_parse(branch_name, &branch))
    return cli_error(s, "unknown branch '%.40s' (prolate, oblate or stomatocyte)", branch_name);
  if (ra && branch != VF_BRANCH_PROLATE)
    return cli_error(s, "aspect=Y is defined on the prolate branch only");
  vf_equilibrium_options o;
  vf_equilibrium_options_default(&o);
  o.tolerance = tol;
  {
    /* N is raised as the shape asks, up to the cap: its arrays must fit before it starts */
    const int cap = o.max_harmonics < VF_MAX_HARMONICS ? o.max_harmonics : VF_MAX_HARMONICS;
    char what[64];
    snprintf(what, sizeof what, "N=%d (the equilibrium's largest)", cap);
    const int r =
        physics_memory_check_bytes(s, vf_memory_estimate_equilibrium(cap), what, "raise the limit");
    if (r != CMD_OK) return r;
  }
  /* Zeroed: on a failure the solver fills it only when it reached a shape at v. */
  vf_equilibrium eq;
  memset(&eq, 0, sizeof eq);
  const vf_equilibrium *start =
      p->have_last_eq && p->last_eq.branch == branch && rv ? &p->last_eq : NULL;
  int st =
      ra ? vf_equilibrium_aspect(aspect, &o, &eq) : vf_equilibrium_solve(v, branch, &o, start, &eq);
  if (st == VF_ENOCONV && eq.n_harmonics > 0 && isfinite(eq.residual))
    return cli_numeric(s, st, "%s v=%.10g: no converged shape (best residual %.3g at N=%d)",
                       vf_equilibrium_branch_name(branch), rv ? v : eq.reduced_volume, eq.residual,
                       eq.n_harmonics);
  if (st == VF_ENOCONV && rv && branch == VF_BRANCH_PROLATE && v < PROLATE_REACH)
    return cli_numeric_text(s,
                            "no converged prolate shape for v = %.10g: below v = %g, the smallest "
                            "reduced volume the equilibrium's resolution (N <= %d harmonics) "
                            "reaches; thinner tubes need more harmonics",
                            v, PROLATE_REACH, o.max_harmonics);
  if (st == VF_ENOCONV)
    return cli_numeric_text(s,
                            "no converged %s shape for %s = %.10g: following the branch from the "
                            "sphere, the continuation stalled before reaching it (at most N = %d "
                            "harmonics)",
                            vf_equilibrium_branch_name(branch), rv ? "v" : "aspect",
                            rv ? v : aspect, o.max_harmonics);
  if (st == VF_EDOMAIN)
    return cli_error(s, "no %s shape at %s=%.10g", vf_equilibrium_branch_name(branch),
                     rv ? "v" : "aspect", rv ? v : aspect);
  if (st) return cli_numeric(s, st, "%s", vf_equilibrium_branch_name(branch));
  int r = scene_new_shape(s, scene, &eq.shape, vf_equilibrium_branch_name(branch));
  if (r != CMD_OK) return r;
  scene->stationary_rate = 0.0;
  double u;
  if (units(s, scene, &u)) return CMD_ERROR;
  p->last_eq = eq;
  p->have_last_eq = 1;
  if (!p->equilibria) p->equilibria = malloc(EQUILIBRIA_MAX * sizeof *p->equilibria);
  if (p->equilibria && p->n_equilibria < EQUILIBRIA_MAX) p->equilibria[p->n_equilibria++] = eq;
  char b1[32], b2[32], b3[32], b4[32];
  fprintf(s->out,
          "equilibrium %s v=%.10g: N=%d nodes=%d iterations=%d residual=%.3g e=%s "
          "(error %.1e) sigma=%s p=%s L/R=%s\n",
          vf_equilibrium_branch_name(branch), eq.reduced_volume, eq.n_harmonics, eq.n_nodes,
          eq.iterations, eq.residual, fmt_num(scene->digits, eq.e, b1), eq.energy_error,
          fmt_num(scene->digits, eq.tension * u * u, b2),
          fmt_num(scene->digits, eq.pressure * u * u * u, b3),
          fmt_num(scene->digits, eq.half_length / eq.central_radius, b4));
  return CMD_OK;
}
