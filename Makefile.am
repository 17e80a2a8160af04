ACLOCAL_AMFLAGS = -I m4
AM_CPPFLAGS = -D_DEFAULT_SOURCE -I$(top_srcdir)/include -I$(top_builddir)
AM_CFLAGS = $(WARN_CFLAGS) $(SANITIZER_FLAGS) $(OPENMP_CFLAGS) $(GSL_CFLAGS)
AM_LDFLAGS = $(SANITIZER_FLAGS)

# The core library: no terminal I/O, no readline or curses on its link line.
lib_LTLIBRARIES = libvesiflow.la
libvesiflow_la_SOURCES = \
	src/core/status.c \
	src/core/shape.c \
	src/core/grid.c \
	src/core/geometry.c \
	src/core/state.c
libvesiflow_la_LIBADD = -lgsl $(CBLAS_LIBS) $(LIBS)
libvesiflow_la_LDFLAGS = -version-info 0:0:0 $(OPENMP_CFLAGS)

vesiflowincludedir = $(includedir)/vesiflow
vesiflowinclude_HEADERS = \
	include/vesiflow/vesiflow.h \
	include/vesiflow/status.h \
	include/vesiflow/shape.h \
	include/vesiflow/grid.h \
	include/vesiflow/geometry.h \
	include/vesiflow/state.h

pkgconfigdir = $(libdir)/pkgconfig
pkgconfig_DATA = vesiflow.pc

# The workbench: only the public API of libvesiflow.
bin_PROGRAMS = vesiflow
vesiflow_SOURCES = \
	src/cli/cli.h \
	src/cli/main.c \
	src/cli/args.c \
	src/cli/exec.c \
	src/cli/commands.c \
	src/cli/scene.c \
	src/cli/expr.c \
	src/cli/repl.c \
	src/cli/plot.c
vesiflow_CFLAGS = $(AM_CFLAGS) $(READLINE_CFLAGS) $(CURSES_CFLAGS)
vesiflow_LDADD = libvesiflow.la $(GSL_LIBS) $(READLINE_LIBS) $(CURSES_LIBS)

dist_man_MANS = man/vesiflow.1 man/vesiflow-commands.7

# Tests: TAP through automake's driver.
LOG_DRIVER = env AM_TAP_AWK='$(AWK)' $(SHELL) $(top_srcdir)/build-aux/tap-driver.sh
TEST_EXTENSIONS = .sh
SH_LOG_DRIVER = $(LOG_DRIVER)
AM_TESTS_ENVIRONMENT = top_srcdir='$(top_srcdir)' top_builddir='$(top_builddir)'; export top_srcdir top_builddir;

check_PROGRAMS = \
	tests/test_shape \
	tests/test_geometry \
	tests/test_state
SH_LOG_COMPILER = $(SHELL)
SH_TESTS = \
	tests/test_cli_invocation.sh \
	tests/test_cli_bad_input.sh \
	tests/test_cli_state.sh \
	tests/test_cli_golden.sh \
	tests/test_man.sh \
	tests/test_plot.sh \
	tests/test_repl.sh
TESTS = $(check_PROGRAMS) $(SH_TESTS)
tests_test_shape_LDADD = libvesiflow.la
tests_test_geometry_LDADD = libvesiflow.la
tests_test_state_LDADD = libvesiflow.la

EXTRA_DIST = build-aux/tap-driver.sh tests/tap.h tests/tap.sh tests/bad_inputs.tsv tests/golden $(SH_TESTS) scripts .ci README.md .clang-format
