/* vesiflow workbench: the full-screen dashboard of `watch` (ncursesw). */
#ifndef VF_DASHBOARD_H
#define VF_DASHBOARD_H

#include "progress_display.h"

/* The dashboard's progress hook, or NULL with the reason in *why when the terminal
 * cannot be used (the caller falls back to line mode).  The screen is entered when
 * the command begins and left when it ends. */
const vf_progress_hook *dashboard_hook(vf_session *s, const char **why);
/* Leave the screen if it is still up (after an error path). */
void dashboard_leave(vf_session *s);

#endif
