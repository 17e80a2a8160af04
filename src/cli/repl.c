/* vesiflow workbench: the interactive loop (GNU readline when built with it),
 * history, tab completion and Ctrl-C at the prompt. */
#include "config.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "repl.h"

#include "commands.h"
#include "diagnostics.h"
#include "input.h"
#include "session.h"
#include "settings.h"

#ifdef HAVE_READLINE
#include <readline/history.h>
#include <readline/readline.h>
#endif

#define PROMPT "vesiflow> "

static void on_sigint(int sig) {
  (void)sig;
  vf_interrupted = 1;
}

void install_sigint(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_sigint;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0; /* no SA_RESTART: a blocking read returns EINTR */
  sigaction(SIGINT, &sa, NULL);
}

#ifdef HAVE_READLINE
static char *history_path(void) {
  const char *env = getenv("VESIFLOW_HISTORY");
  if (env) return *env ? strdup(env) : NULL; /* empty: no history file */
  const char *home = getenv("HOME");
  if (!home || !*home) return NULL;
  size_t n = strlen(home) + 32;
  char *p = malloc(n);
  if (p) snprintf(p, n, "%s/.vesiflow_history", home);
  return p;
}

/* The history through the atomic writer, private (0600) as readline makes it: a full disk
 * or a kill at the exit leaves the previous history whole, and the failure is said. */
static void history_save(vf_session *s, const char *path) {
  HIST_ENTRY **list = history_list();
  char *text = NULL, err[VF_STATE_ERROR_MAX];
  size_t len = 0;
  FILE *f = open_memstream(&text, &len);
  if (!f) return;
  for (int i = 0; list && list[i]; ++i) fprintf(f, "%s\n", list[i]->line);
  if (fclose(f) != 0)
    cli_diag(s, "warning", "history not saved: out of memory");
  else if (vf_write_file_atomic_mode(path, text, len, 0600, err, sizeof err) != VF_OK) {
    char msg[VF_STATE_ERROR_MAX + 32];
    snprintf(msg, sizeof msg, "history not saved: %s", err);
    cli_diag(s, "warning", msg);
  }
  free(text);
}

/* ---- completion ---- */

static const char *const *complete_list;
static const char *(*complete_name)(int i); /* instead of complete_list: the i-th, or NULL */
static int complete_index;
static int complete_commands;

static char *list_generator(const char *text, int state) {
  static size_t len;
  if (!state) {
    complete_index = 0;
    len = strlen(text);
  }
  if (complete_commands) {
    while (complete_index < vf_n_commands) {
      const char *name = vf_commands[complete_index++].name;
      if (strncmp(name, text, len) == 0) return strdup(name);
    }
    return NULL;
  }
  for (;;) {
    const char *name = complete_name   ? complete_name(complete_index)
                       : complete_list ? complete_list[complete_index]
                                       : NULL;
    if (!name) return NULL;
    ++complete_index;
    if (strncmp(name, text, len) == 0) return strdup(name);
  }
}

static const char *const spheroid_words[] = {"v=", "oblate", "prolate", "N=", NULL};
static const char *const sphere_words[] = {"N=", NULL};
static const char *const plot_words[] = {"shape", "to", "script", NULL};
static const char *const record_words[] = {"stop", NULL};

/* The words of the current command before the cursor: command name and count. */
static char **vf_completion(const char *text, int start, int end) {
  (void)end;
  rl_attempted_completion_over = 1;
  /* Find the start of the current command (after the last ';'). */
  int cs = start;
  while (cs > 0 && rl_line_buffer[cs - 1] != ';') --cs;
  char cmd[64] = "", first_arg[64] = "";
  int nwords = 0;
  {
    const char *p = rl_line_buffer + cs, *stop = rl_line_buffer + start;
    while (p < stop) {
      while (p < stop && (*p == ' ' || *p == '\t')) ++p;
      if (p >= stop) break;
      const char *w = p;
      while (p < stop && *p != ' ' && *p != '\t') ++p;
      size_t n = (size_t)(p - w);
      if (nwords == 0 && n < sizeof cmd) memcpy(cmd, w, n), cmd[n] = 0;
      if (nwords == 1 && n < sizeof first_arg) memcpy(first_arg, w, n), first_arg[n] = 0;
      ++nwords;
    }
  }
  complete_commands = 0;
  complete_list = NULL;
  complete_name = NULL;
  if (nwords == 0) {
    complete_commands = 1;
    return rl_completion_matches(text, list_generator);
  }
  const vf_command *c = command_find(cmd);
  if (!c) return NULL;
  switch (c->completion) {
  case COMPLETE_FILE:
    if (strcmp(cmd, "plot") == 0 && nwords == 1) {
      complete_list = plot_words;
      break;
    }
    if (strcmp(cmd, "record") == 0 && nwords == 1 && *text == 's') {
      complete_list = record_words;
      break;
    }
    rl_attempted_completion_over = 0;
    return rl_completion_matches(text, rl_filename_completion_function);
  case COMPLETE_COMMAND: complete_commands = 1; break;
  case COMPLETE_NAME: complete_name = show_name; break;
  case COMPLETE_SET: { /* set NAME VALUE (or NAME=VALUE): the names, then NAME's words */
    if (nwords == 1) {
      complete_name = setting_name;
      break;
    }
    const size_t n = strlen(first_arg);
    if (n > 0 && first_arg[n - 1] == '=') first_arg[n - 1] = 0;
    const vf_setting *st = nwords == 2 ? setting_find(first_arg) : NULL;
    if (!st || !st->words) return NULL;
    complete_list = st->words;
    break;
  }
  default:
    if (strcmp(cmd, "spheroid") == 0)
      complete_list = spheroid_words;
    else if (strcmp(cmd, "sphere") == 0)
      complete_list = sphere_words;
    else
      return NULL;
  }
  rl_completion_append_character = ' ';
  return rl_completion_matches(text, list_generator);
}

/* Ctrl-C at the prompt: clear the line and prompt again. */
static int signal_hook(void) {
  if (vf_interrupted) {
    vf_interrupted = 0;
    rl_replace_line("", 0);
    rl_crlf();
    rl_on_new_line();
    rl_redisplay();
  }
  return 0;
}
#endif

#ifdef HAVE_READLINE
static long next_readline(vf_line_source *src) {
  free(src->line);
  src->line = NULL;
  src->cap = 0;
  char *line = readline(PROMPT);
  if (!line) {
    fputc('\n', stdout);
    return VF_READ_EOF;
  }
  src->line = line;
  src->cap = strlen(line) + 1;
  if (*line) {
    HIST_ENTRY *last = history_length > 0 ? history_get(history_base + history_length - 1) : NULL;
    if (!last || strcmp(last->line, line) != 0) add_history(line);
  }
  return src->cap - 1 > VF_LINE_MAX ? VF_READ_TOO_LONG : (long)(src->cap - 1);
}
#else
static long next_prompt_line(vf_line_source *src) {
  fputs(PROMPT, stdout);
  fflush(stdout);
  ssize_t n = getline(&src->line, &src->cap, stdin);
  if (n < 0) {
    fputc('\n', stdout);
    if (vf_interrupted) {
      clearerr(stdin);
      return VF_READ_AGAIN;
    }
    return VF_READ_EOF;
  }
  if (n > 0 && src->line[n - 1] == '\n') src->line[--n] = 0;
  return n > VF_LINE_MAX ? VF_READ_TOO_LONG : (long)n;
}
#endif

int run_interactive(vf_session *s) {
  vf_input in = {.name = "<tty>", .interactive = 1};
  vf_line_source src = {.interactive = 1};
#ifdef HAVE_READLINE
  char *hist = history_path();
  rl_readline_name = "vesiflow";
  rl_attempted_completion_function = vf_completion;
  rl_basic_word_break_characters = " \t\n;=";
  rl_catch_signals = 0;
  rl_signal_event_hook = signal_hook;
  using_history();
  stifle_history(2000);
  if (hist) read_history(hist);
  src.next = next_readline;
#else
  src.next = next_prompt_line;
#endif
  int status = process_input(s, &src, &in);
#ifdef HAVE_READLINE
  if (hist) {
    history_save(s, hist);
    free(hist);
  }
#endif
  return status;
}
