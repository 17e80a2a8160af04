/* vesiflow workbench: plots through gnuplot. */
#include <stdlib.h>

#include "cli.h"

int cmd_plot(vf_session *s, vf_scene *scene, vf_args *a);

int cmd_plot(vf_session *s, vf_scene *scene, vf_args *a) {
  (void)scene;
  (void)a;
  return cli_error(s, "not implemented yet");
}

void plot_close(vf_session *s) { (void)s; }
