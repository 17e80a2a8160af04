/* vesiflow workbench: the bottom layer -- the error of the current command, diagnostics
 * with their location, Ctrl-C's flag and the session's clean-up registry (diagnostics.c). */
#ifndef VF_DIAGNOSTICS_H
#define VF_DIAGNOSTICS_H

#include "session.h"

extern volatile sig_atomic_t vf_interrupted; /* Ctrl-C (the signal handler of repl.c) */

/* `fn` frees the module's state when the session ends: registered by the module when
 * it first keeps state in the session, once (0), or -1 when the registry is full. */
int session_on_free(vf_session *s, vf_cleanup_fn fn);
/* Runs the registered clean-ups, the last registered first (session_free). */
void session_run_cleanups(vf_session *s);
/* Report an error of the current command (formatted with location by the caller of
 * the command).  Always returns CMD_ERROR; cli_numeric reports a failure of the core
 * (CMD_NUMERIC), with the core status's words; cli_numeric_text without them. */
int cli_error(vf_session *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
int cli_numeric(vf_session *s, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int cli_numeric_text(vf_session *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Print a diagnostic with the current location ("FILE:LINE: " in scripts). */
void cli_diag(vf_session *s, const char *kind, const char *msg);

#endif
