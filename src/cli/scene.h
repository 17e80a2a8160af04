/* vesiflow workbench: the scene -- its units, tolerances, number format and the cache of
 * its values (scene.c). */
#ifndef VF_SCENE_H
#define VF_SCENE_H

#include "session.h"

void scene_init(vf_scene *scene);

/* Observables on a node grid refined until they meet scene->tol. */
int scene_observables(const vf_scene *scene, vf_observables *out);

/* Length unit for reports, in internal units: a = (3V/4pi)^(1/3) or R0. */
int scene_length_unit(const vf_scene *scene, double *unit, char *err, size_t esz);
/* The same, kept in the session for the next value of the same reference (scene.c). */
int scene_cached_length_unit(struct vf_session *s, const vf_scene *scene, double *unit, char *err,
                             size_t esz);
/* scene_observables, kept in the session for the next value of the same shape. */
int scene_cached_observables(struct vf_session *s, const vf_scene *scene, vf_observables *o);
/* The coefficient tail above which a run, a branch (continue refine) or a barrier path
 * raises N: 10 tol, within [1e-10, 1e-6]. */
double scene_tail_tolerance(const vf_scene *scene);

void scene_value_cache_free(vf_session *s);
/* The names `show` computes from the scene, NULL-terminated (values.c computes them). */
extern const char *const vf_computed_names[];

/* The target profile of the tangential gauge set for the scene (set grading, set neck). */
void scene_gauge_profile(const vf_scene *scene, vf_gauge_profile *g);
/* Format a number for output with `digits` significant digits (%.*g; the scene's
 * `set digits`, VF_DIGITS_FULL for data that must read back exactly), -0 printed as 0,
 * "undefined" when not finite. */
const char *fmt_num(int digits, double x, char buf[32]);

#endif
