/* vesiflow workbench: the terminal: the prompt with line editing, history and completion
 * (repl.c). */
#ifndef VF_REPL_H
#define VF_REPL_H

#include "session.h"

/* The interactive loop (readline when available). */
int run_interactive(vf_session *s);

/* Ctrl-C sets vf_interrupted (repl.c) */
void install_sigint(void);

#endif
