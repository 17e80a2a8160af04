/* vesiflow workbench: `plot`: gnuplot through a pipe (plot.c). */
#ifndef VF_PLOT_H
#define VF_PLOT_H

#include "args.h"

/* plot WHAT [to FILE] ...: gnuplot through a pipe */
int cmd_plot(vf_session *s, vf_scene *scene, vf_args *a);
void plot_close(vf_session *s);
/* An interactive session with a display plots in gnuplot's window (set terminal window). */
void plot_default_terminal(vf_session *s);

#endif
