/* vesiflow workbench: the kinds of plot (plot_kinds.c), for the command (plot.c). */
#ifndef VF_PLOT_KINDS_H
#define VF_PLOT_KINDS_H

#include "plot_data.h"

/* The kinds, in the order `plot` lists them (plot_kinds.c). */
extern const plot_kind plot_kinds[];
extern const int n_plot_kinds;

#endif
