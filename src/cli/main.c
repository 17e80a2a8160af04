/* vesiflow: the workbench program (invocation and options; see vesiflow(1)). */
#include "config.h"

#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <gsl/gsl_errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "commands.h"
#include "input.h"
#include "plot.h"
#include "record.h"
#include "repl.h"
#include "session.h"
#include "settings.h"

#ifdef __GLIBC__
#include <malloc.h>
#endif

#ifdef HAVE_OPENBLAS_SET_NUM_THREADS
void openblas_set_num_threads(int threads);
#endif

static void usage(FILE *f) {
  fprintf(f, "Usage: vesiflow [OPTION...] [FILE [ARG...]]\n"
             "Axisymmetric vesicle dynamics in extensional flow: an interactive workbench.\n"
             "\n"
             "  -e CMDS          run the commands CMDS (may be repeated)\n"
             "  -f FILE          run the script FILE ('-' for standard input)\n"
             "  -D NAME=VALUE    define $NAME for scripts\n"
             "  -k, --keep-going continue after errors in scripts\n"
             "  -n               do not read ~/.vesiflowrc\n"
             "  -q, --quiet      no banner\n"
             "  --syntax-only    check the commands (quotes, variables, command names);\n"
             "                   run none of them\n"
             "  -h, --help       this help\n"
             "  -V, --version    version\n"
             "\n"
             "Without -e, -f or FILE, commands are read from the terminal (with line\n"
             "editing) or from standard input. Exit status: 0 ok, 1 script error,\n"
             "2 usage error, 3 numerical failure. See vesiflow(1), vesiflow-commands(7).\n");
}

static int status_to_exit(int worst) {
  if (worst == CMD_NUMERIC) return VF_EXIT_NUMERIC;
  if (worst != CMD_OK) return VF_EXIT_SCRIPT;
  return VF_EXIT_OK;
}

static int worse(int a, int b) {
  if (a == CMD_NUMERIC || b == CMD_NUMERIC) return CMD_NUMERIC;
  return a > b ? a : b;
}

static int add_define(vf_session *s, const char *def) {
  const char *eq = strchr(def, '=');
  if (!eq || eq == def) return -1;
  for (const char *p = def; p < eq; ++p)
    if (!(isalnum((unsigned char)*p) || *p == '_') || (p == def && isdigit((unsigned char)*p)))
      return -1;
  vf_define *d = realloc(s->defines, (size_t)(s->ndefines + 1) * sizeof *d);
  if (!d) return -1;
  s->defines = d;
  d[s->ndefines].name = strndup(def, (size_t)(eq - def));
  d[s->ndefines].value = strdup(eq + 1);
  if (!d[s->ndefines].name || !d[s->ndefines].value) return -1;
  ++s->ndefines;
  return 0;
}

/* Report an error left by a command run outside any input (a missing script). */
static void report_top(vf_session *s) {
  if (s->err_set) {
    fprintf(stderr, "vesiflow: %s\n", s->err);
    s->err_set = 0;
  }
}

/* Under an address-space limit OpenBLAS's own thread, started when the library loads, may
 * spin for ever on a work buffer it cannot get, and so may any thread that calls it beside
 * another (each takes a buffer of 128 MB).  So the program starts itself again once with
 * OPENBLAS_NUM_THREADS=1, under which OpenBLAS starts no thread of its own, and on one
 * OpenMP thread whatever OMP_NUM_THREADS says (two threads whose buffers do not both fit
 * would hang; vf_memory_prepare takes the one buffer first). */
static void restart_on_one_thread_if_limited(char **argv) {
  struct rlimit rl;
  if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
    int changed = 0; /* once set, both are there: the program starts again only once */
    if (!getenv("OPENBLAS_NUM_THREADS")) changed |= setenv("OPENBLAS_NUM_THREADS", "1", 1) == 0;
    const char *omp = getenv("OMP_NUM_THREADS");
    if (!omp || strcmp(omp, "1") != 0) changed |= setenv("OMP_NUM_THREADS", "1", 1) == 0;
    if (changed) execv("/proc/self/exe", argv); /* on failure, go on as we are */
  }
}

/* The numerical libraries' threads and glibc's allocator, set for the core's work. */
static void tune_libraries(void) {
#ifdef HAVE_OPENBLAS_SET_NUM_THREADS
  /* The matrices here are small (2n <= 2048) and the parallelism is OpenMP's
   * (quadrature targets, Jacobian columns): OpenBLAS's own threads would spin
   * against those and cost more than they give (docs/performance.md, "The Stokes
   * core"). */
  openblas_set_num_threads(1);
#endif
#if defined(__GLIBC__) && defined(M_MMAP_THRESHOLD)
  /* The Jacobian's work arrays (50 MB at N = 324) are allocated and freed at every
   * evaluation; above glibc's mmap threshold (at most 32 MB by default) each would
   * be mapped afresh and faulted in page by page (docs/performance.md, "Barriers: what
   * a path point costs").  Kept in the heap, they are reused.  Not under an
   * address-space limit: memory kept in the heap is not given back, and there the limit
   * needs it back after each large command. */
  struct rlimit rl;
  if (getrlimit(RLIMIT_AS, &rl) != 0 || rl.rlim_cur == RLIM_INFINITY) {
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
  } else {
    /* one heap for all threads: each thread's own arena would hold 64 MB of the
     * limited address space */
    mallopt(M_ARENA_MAX, 1);
  }
#endif
}

/* What the command line asks for: the -e strings, the script and its arguments. */
typedef struct invocation {
  const char **exprs; /* the -e options, in order */
  int n_exprs;
  const char *script; /* -f FILE or FILE, NULL for none; "-" is standard input */
  char **script_argv;
  int script_argc;
  int no_rc; /* -n */
} invocation;

/* What the readers of the command line return when the session is to run (else the exit
 * status). */
#define RUN_SESSION (-1)

static const struct option long_options[] = {
    {"keep-going", no_argument, NULL, 'k'},
    {"quiet", no_argument, NULL, 'q'},
    {"help", no_argument, NULL, 'h'},
    {"version", no_argument, NULL, 'V'},
    {"list-commands", no_argument, NULL, 'L'},
    {"list-names", no_argument, NULL, 'N'},
    {"list-settings", no_argument, NULL, 'S'},
    {"syntax-only", no_argument, NULL, 'C'},
    {NULL, 0, NULL, 0},
};

/* The options before FILE: the session's flags and -D definitions into `s`, -e and -f
 * into `inv`; the options that only print (-h, -V, the lists) print here. */
static int parse_options(vf_session *s, int argc, char **argv, invocation *inv) {
  int c;
  opterr = 0;
  while ((c = getopt_long(argc, argv, "+e:f:D:knqhV", long_options, NULL)) != -1) {
    switch (c) {
    case 'e': inv->exprs[inv->n_exprs++] = optarg; break;
    case 'f':
      if (inv->script) {
        fprintf(stderr, "vesiflow: only one -f FILE\n");
        return VF_EXIT_USAGE;
      }
      inv->script = optarg;
      break;
    case 'D':
      if (add_define(s, optarg) < 0) {
        fprintf(stderr, "vesiflow: -D %s: expected NAME=VALUE with an identifier NAME\n", optarg);
        return VF_EXIT_USAGE;
      }
      break;
    case 'k': s->keep_going = 1; break;
    case 'n': inv->no_rc = 1; break;
    case 'q': s->quiet = 1; break;
    case 'C': s->syntax_only = 1; break;
    case 'h': usage(stdout); return VF_EXIT_OK;
    case 'V': printf("vesiflow %s\n", PACKAGE_VERSION); return VF_EXIT_OK;
    case 'L':
      for (int i = 0; i < vf_n_commands; ++i) printf("%s\n", vf_commands[i].name);
      return VF_EXIT_OK;
    case 'N':
      for (int i = 0; show_name(i); ++i) printf("%s\n", show_name(i));
      return VF_EXIT_OK;
    case 'S':
      for (int i = 0; setting_name(i); ++i) printf("%s\n", setting_name(i));
      return VF_EXIT_OK;
    default:
      if (optopt && strchr("efD", optopt))
        fprintf(stderr, "vesiflow: option -%c needs an argument\n", optopt);
      else if (optopt)
        fprintf(stderr, "vesiflow: unknown option -%c\n", optopt);
      else
        fprintf(stderr, "vesiflow: unknown option %s\n", argv[optind - 1]);
      fprintf(stderr, "Try 'vesiflow --help'.\n");
      return VF_EXIT_USAGE;
    }
  }
  return RUN_SESSION;
}

/* FILE [ARG...] after the options, or -f FILE alone: the script and its $0..$9. */
static int take_script_arguments(int argc, char **argv, invocation *inv) {
  if (optind < argc) {
    if (inv->script) {
      fprintf(stderr, "vesiflow: give the script either with -f or as FILE, not both\n");
      return VF_EXIT_USAGE;
    }
    inv->script = argv[optind];
    inv->script_argv = argv + optind;
    inv->script_argc = argc - optind;
    if (inv->script_argc > 10) {
      fprintf(stderr, "vesiflow: at most 9 script arguments\n");
      return VF_EXIT_USAGE;
    }
  } else if (inv->script) {
    inv->script_argv = (char **)&inv->script;
    inv->script_argc = 1;
  }
  return RUN_SESSION;
}

/* A script that cannot be read is a usage error, said before anything runs. */
static int check_script_readable(const char *script) {
  if (!script || strcmp(script, "-") == 0) return RUN_SESSION;
  struct stat sb;
  if (stat(script, &sb) != 0 || S_ISDIR(sb.st_mode) || access(script, R_OK) != 0) {
    fprintf(stderr, "vesiflow: %s: %s\n", script,
            stat(script, &sb) != 0 ? strerror(errno)
            : S_ISDIR(sb.st_mode)  ? "is a directory"
                                   : strerror(EACCES));
    return VF_EXIT_USAGE;
  }
  return RUN_SESSION;
}

/* ~/.vesiflowrc, when there is one.  A bad line of it is reported (FILE:LINE) but is not
 * the session's failure: the commands and the exit status are the user's. */
static void run_settings_file(vf_session *s) {
  const char *home = getenv("HOME");
  if (!home || !*home) return;
  size_t n = strlen(home) + 32;
  char *rc_path = malloc(n);
  if (!rc_path) return;
  snprintf(rc_path, n, "%s/.vesiflowrc", home);
  if (access(rc_path, F_OK) == 0) {
    if (run_file(s, rc_path, 0, NULL) != CMD_OK)
      fprintf(stderr,
              "vesiflow: %s: the rest of the settings file was skipped at the error above "
              "(the session goes on; -n reads no settings file)\n",
              rc_path);
    report_top(s);
  }
  free(rc_path);
}

/* The inputs in their order: the -e strings, the script, else the terminal or standard
 * input; returns the worst status. */
static int run_inputs(vf_session *s, const invocation *inv) {
  int worst = CMD_OK;
  if (inv->n_exprs > 0) {
    /* the -e options are one input: its lines numbered on from one -e to the next (so
     * "-e:LINE" names the line), stopped at the first error unless -k */
    vf_input ein = {.name = "-e"};
    vf_line_source src = input_texts(inv->exprs, inv->n_exprs);
    worst = process_input(s, &src, &ein);
    if (worst != CMD_OK && !s->keep_going) return worst;
  }
  if (inv->script && !s->quit && (worst == CMD_OK || s->keep_going)) {
    worst = worse(worst, run_file(s, inv->script, inv->script_argc, inv->script_argv));
    report_top(s);
  }
  const int batch = inv->n_exprs > 0 || inv->script;
  if (!batch && !s->quit) {
    if (isatty(STDIN_FILENO)) {
      if (!s->quiet)
        printf("vesiflow %s: vesicles in extensional flow. 'help' lists the commands, "
               "'quit' ends.\n",
               PACKAGE_VERSION);
      plot_default_terminal(s);
      run_interactive(s);
    } else {
      vf_input in = {.name = "<stdin>"};
      vf_line_source src = input_file(stdin);
      worst = worse(worst, process_input(s, &src, &in));
    }
  }
  return worst;
}

/* The end of the session: the recording closed and the output flushed, either of which
 * can still fail the session. */
static int finish_session(vf_session *s, int worst) {
  if (s->record) {
    if (record_stop(s) != CMD_OK) {
      fprintf(stderr, "vesiflow: record: %s\n", s->err);
      worst = worse(worst, CMD_ERROR);
    }
  }
  if (fflush(stdout) != 0 || ferror(stdout)) {
    fprintf(stderr, "vesiflow: error writing the output\n");
    if (worst == CMD_OK) worst = CMD_ERROR;
  }
  return worst;
}

/* The command line read and checked: RUN_SESSION, or the exit status. */
static int read_command_line(vf_session *s, int argc, char **argv, invocation *inv) {
  int rc = parse_options(s, argc, argv, inv);
  if (rc == RUN_SESSION) rc = take_script_arguments(argc, argv, inv);
  if (rc == RUN_SESSION) rc = check_script_readable(inv->script);
  return rc;
}

/* The session: Ctrl-C's handler, the settings file, the inputs; its exit status. */
static int run_session(vf_session *s, const invocation *inv) {
  install_sigint();
  if (!inv->no_rc) run_settings_file(s);
  return status_to_exit(finish_session(s, run_inputs(s, inv)));
}

int main(int argc, char **argv) {
  restart_on_one_thread_if_limited(argv);
  gsl_set_error_handler_off();
  tune_libraries();
  {
    char err[256];
    if (vf_memory_prepare(err, sizeof err) != VF_OK) {
      fprintf(stderr, "vesiflow: %s\n", err);
      return 2;
    }
  }
  signal(SIGPIPE, SIG_IGN);
  vf_session s;
  session_init(&s);
  invocation inv = {.exprs = calloc((size_t)argc + 1, sizeof *inv.exprs)};
  if (!inv.exprs) {
    fprintf(stderr, "vesiflow: out of memory\n");
    return VF_EXIT_NUMERIC;
  }
  int rc = read_command_line(&s, argc, argv, &inv);
  if (rc == RUN_SESSION) rc = run_session(&s, &inv);
  session_free(&s);
  free(inv.exprs);
  return rc;
}
