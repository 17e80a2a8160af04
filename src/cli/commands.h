/* vesiflow workbench: the command table that the dispatcher, `help`, the completion and
 * --list-commands read (commands.c). */
#ifndef VF_COMMANDS_H
#define VF_COMMANDS_H

#include "args.h"

typedef int (*vf_handler)(struct vf_session *s, vf_scene *scene, vf_args *args);

typedef struct vf_command {
  const char *name;
  const char *synopsis; /* argument synopsis, e.g. "v=X [oblate] [N=n]" */
  const char *summary;  /* one line */
  const char *help;     /* long help, several lines */
  vf_handler handler;
  int completion; /* what to complete after the name: COMPLETE_* */
  int flags;      /* VF_CMD_* */
} vf_command;

enum {
  VF_CMD_NO_RECORD = 1, /* not written by `record` */
  VF_CMD_HEAVY = 2,     /* computes for long or touches files: the fuzzer dispatches it only */
  VF_CMD_WATCHABLE = 4  /* a long command `watch` can show */
};

enum { COMPLETE_NONE = 0, COMPLETE_FILE, COMPLETE_COMMAND, COMPLETE_NAME, COMPLETE_SET };

extern const vf_command vf_commands[];
extern const int vf_n_commands;
const vf_command *command_find(const char *name);

#endif
