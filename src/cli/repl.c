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
#include "plot_kinds.h"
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
  else if (vf_file_write_atomic_mode(path, text, len, 0600, err, sizeof err) != VF_OK) {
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

/* Completion words from a command's synopsis, the one text help shows too: literal
 * lowercase words and alternatives ("sym|asym|all", "sweep"), keys of key=VALUE
 * ("rate="), or, for `key`, its enumerated values ("branch=prolate|oblate|stomatocyte").
 * A group whose first alternative is a metavariable ("X", "FILE.png|svg|pdf") gives none. */
#define COMPLETE_WORDS_MAX 96
static char word_buf[COMPLETE_WORDS_MAX][40];
static const char *word_list[COMPLETE_WORDS_MAX + 1];
static int word_count;

static void word_add(const char *w, size_t n) {
  if (word_count >= COMPLETE_WORDS_MAX || n == 0 || n >= sizeof word_buf[0]) return;
  for (int i = 0; i < word_count; ++i)
    if (strlen(word_list[i]) == n && strncmp(word_list[i], w, n) == 0) return;
  memcpy(word_buf[word_count], w, n);
  word_buf[word_count][n] = 0;
  word_list[word_count] = word_buf[word_count];
  word_list[++word_count] = NULL;
}

static int lower(char c) { return c >= 'a' && c <= 'z'; }

/* The '|'-separated lowercase alternatives of g[0..n) */
static void alternatives_add(const char *g, size_t n) {
  const char *end = g + n;
  while (g < end) {
    const char *bar = memchr(g, '|', (size_t)(end - g));
    const char *stop = bar ? bar : end;
    if (lower(*g)) word_add(g, (size_t)(stop - g));
    g = bar ? bar + 1 : end;
  }
}

static void synopsis_words(const char *syn, const char *key) {
  for (const char *p = syn ? syn : ""; *p;) {
    while (*p && strchr(" []", *p)) ++p;
    const char *g = p;
    while (*p && !strchr(" []", *p)) ++p;
    const size_t n = (size_t)(p - g);
    if (n == 0 || !lower(*g)) continue;
    const char *eq = memchr(g, '=', n);
    if (eq) {
      const size_t kl = (size_t)(eq - g);
      if (!key)
        word_add(g, kl + 1);
      else if (strlen(key) == kl && strncmp(g, key, kl) == 0)
        alternatives_add(eq + 1, n - kl - 1);
    } else if (!key) {
      alternatives_add(g, n);
    }
  }
}

static void words_reset(void) {
  word_count = 0;
  word_list[0] = NULL;
}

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
  /* the word before the cursor, and the key when the cursor follows "key=" */
  char prev[64] = "", key[64] = "";
  {
    int e = start, b;
    if (e > cs && rl_line_buffer[e - 1] == '=') {
      b = e - 1;
      while (b > cs && rl_line_buffer[b - 1] != ' ' && rl_line_buffer[b - 1] != '\t') --b;
      if (e - 1 - b > 0 && (size_t)(e - 1 - b) < sizeof key)
        memcpy(key, rl_line_buffer + b, (size_t)(e - 1 - b)), key[e - 1 - b] = 0;
    }
    while (e > cs && rl_line_buffer[e - 1] != ' ' && rl_line_buffer[e - 1] != '\t') --e;
    while (e > cs && (rl_line_buffer[e - 1] == ' ' || rl_line_buffer[e - 1] == '\t')) --e;
    b = e;
    while (b > cs && rl_line_buffer[b - 1] != ' ' && rl_line_buffer[b - 1] != '\t') --b;
    if (e - b > 0 && (size_t)(e - b) < sizeof prev)
      memcpy(prev, rl_line_buffer + b, (size_t)(e - b)), prev[e - b] = 0;
  }
  words_reset();
  switch (c->completion) {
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
  default: /* the synopsis' words; after "to" or "script", and where none match, files */
    if (*key) {
      synopsis_words(c->synopsis, key);
    } else if (strcmp(prev, "to") != 0 && strcmp(prev, "script") != 0) {
      if (strcmp(cmd, "plot") == 0) {
        for (int i = 0; i < n_plot_kinds; ++i)
          if (nwords == 1)
            word_add(plot_kinds[i].name, strlen(plot_kinds[i].name));
          else if (strcmp(first_arg, plot_kinds[i].name) == 0)
            synopsis_words(plot_kinds[i].words, NULL);
        if (nwords > 1) synopsis_words(c->synopsis, NULL);
      } else {
        synopsis_words(c->synopsis, NULL);
      }
    }
    int any = 0;
    for (int i = 0; i < word_count && !any; ++i)
      any = strncmp(word_list[i], text, strlen(text)) == 0;
    if (!any) {
      if (c->completion != COMPLETE_FILE) return NULL;
      rl_attempted_completion_over = 0;
      return rl_completion_matches(text, rl_filename_completion_function);
    }
    complete_list = word_list;
  }
  rl_completion_append_character = ' ';
  char **matches = rl_completion_matches(text, list_generator);
  /* "key=" takes its value next to it */
  if (matches && !matches[1] && matches[0][0] && matches[0][strlen(matches[0]) - 1] == '=')
    rl_completion_suppress_append = 1;
  return matches;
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
