ACLOCAL_AMFLAGS = -I m4
AM_CPPFLAGS = -D_DEFAULT_SOURCE -I$(top_srcdir)/include -I$(top_builddir)
AM_CFLAGS = $(WARN_CFLAGS) $(SANITIZER_FLAGS) $(OPENMP_CFLAGS) $(GSL_CFLAGS)
AM_LDFLAGS = $(SANITIZER_FLAGS)

# The core library: no terminal I/O, no readline or curses on its link line.
lib_LTLIBRARIES = libvesiflow.la
libvesiflow_la_SOURCES = \
	src/core/status.c \
	src/core/shape.c \
	src/core/contour.c \
	src/core/gauge.c \
	src/core/grid.c \
	src/core/geometry.c \
	src/core/stepper.c \
	src/core/newton.c \
	src/core/continuation.c \
	src/core/fit.c \
	src/core/dynamics.c \
	src/core/stationary.c \
	src/core/fold.c \
	src/core/spectrum.c \
	src/core/equilibrium.c \
	src/core/blas_impl.h \
	src/core/lu_impl.h \
	src/core/elliptic_impl.h \
	src/core/gauss_impl.h \
	src/core/gsl_guard_impl.h \
	src/core/geometry_impl.h \
	src/core/elliptic.c \
	src/core/kernel_impl.h \
	src/core/kernel.c \
	src/core/meridian.c \
	src/core/quadrature.c \
	src/core/tension.c \
	src/core/velocity.c \
	src/core/flow_impl.h \
	src/core/flow.c \
	src/core/field.c \
	src/core/pulling_impl.h \
	src/core/pulling.c \
	src/core/pulling_work.c \
	src/core/pulling_path.c \
	src/core/pulling_barrier.c \
	src/core/slender.c \
	src/core/barrier.c \
	src/core/resolution.c \
	src/core/memory.c \
	src/core/file_impl.h \
	src/core/file.c \
	src/core/state.c
libvesiflow_la_CFLAGS = $(AM_CFLAGS) $(STRICT_CFLAGS) $(VISIBILITY_CFLAGS)
libvesiflow_la_LIBADD = -lgsl $(CBLAS_LIBS) $(LIBS)
libvesiflow_la_LDFLAGS = -version-info 0:0:0 $(OPENMP_CFLAGS)

vesiflowincludedir = $(includedir)/vesiflow
vesiflowinclude_HEADERS = \
	include/vesiflow/vesiflow.h \
	include/vesiflow/field.h \
	include/vesiflow/status.h \
	include/vesiflow/shape.h \
	include/vesiflow/contour.h \
	include/vesiflow/gauge.h \
	include/vesiflow/grid.h \
	include/vesiflow/geometry.h \
	include/vesiflow/stepper.h \
	include/vesiflow/newton.h \
	include/vesiflow/continuation.h \
	include/vesiflow/fit.h \
	include/vesiflow/dynamics.h \
	include/vesiflow/stationary.h \
	include/vesiflow/fold.h \
	include/vesiflow/spectrum.h \
	include/vesiflow/equilibrium.h \
	include/vesiflow/elliptic.h \
	include/vesiflow/kernel.h \
	include/vesiflow/meridian.h \
	include/vesiflow/quadrature.h \
	include/vesiflow/tension.h \
	include/vesiflow/velocity.h \
	include/vesiflow/flow.h \
	include/vesiflow/pulling.h \
	include/vesiflow/slender.h \
	include/vesiflow/barrier.h \
	include/vesiflow/export.h \
	include/vesiflow/resolution.h \
	include/vesiflow/memory.h \
	include/vesiflow/file.h \
	include/vesiflow/state.h

pkgconfigdir = $(libdir)/pkgconfig
pkgconfig_DATA = vesiflow.pc

# The workbench: only the public API of libvesiflow.
bin_PROGRAMS = vesiflow
vesiflow_SOURCES = \
	src/cli/args.h \
	src/cli/autosave.h \
	src/cli/barrier.h \
	src/cli/commands.h \
	src/cli/dashboard.h \
	src/cli/diagnostics.h \
	src/cli/dispatch.h \
	src/cli/expr.h \
	src/cli/input.h \
	src/cli/physics.h \
	src/cli/physics_commands.h \
	src/cli/plot.h \
	src/cli/plot_data.h \
	src/cli/plot_kinds.h \
	src/cli/progress.h \
	src/cli/progress_display.h \
	src/cli/record.h \
	src/cli/repl.h \
	src/cli/scene.h \
	src/cli/session.h \
	src/cli/settings.h \
	src/cli/values.h \
	src/cli/args.c \
	src/cli/autosave.c \
	src/cli/barrier.c \
	src/cli/commands.c \
	src/cli/continue_commands.c \
	src/cli/contour.c \
	src/cli/diagnostics.c \
	src/cli/dispatch.c \
	src/cli/dynamics_commands.c \
	src/cli/equilibrium_commands.c \
	src/cli/expr.c \
	src/cli/field.c \
	src/cli/fold_commands.c \
	src/cli/input.c \
	src/cli/main.c \
	src/cli/physics.c \
	src/cli/plot.c \
	src/cli/plot_data.c \
	src/cli/plot_kinds.c \
	src/cli/progress.c \
	src/cli/progress_display.c \
	src/cli/record.c \
	src/cli/repl.c \
	src/cli/scene.c \
	src/cli/settings.c \
	src/cli/spectrum_commands.c \
	src/cli/stationary_commands.c \
	src/cli/table_commands.c \
	src/cli/values.c
if HAVE_CURSES
vesiflow_SOURCES += src/cli/dashboard.c
endif
vesiflow_CFLAGS = $(AM_CFLAGS) $(STRICT_CFLAGS) $(READLINE_CFLAGS) $(CURSES_CFLAGS)
vesiflow_LDADD = libvesiflow.la $(GSL_LIBS) $(READLINE_LIBS) $(CURSES_LIBS)

dist_man_MANS = man/vesiflow.1 man/vesiflow-commands.7

# Tests: TAP through automake's driver.
LOG_DRIVER = env AM_TAP_AWK='$(AWK)' $(SHELL) $(top_srcdir)/build-aux/tap-driver.sh
TEST_EXTENSIONS = .sh
SH_LOG_DRIVER = $(LOG_DRIVER)
AM_TESTS_ENVIRONMENT = top_srcdir='$(top_srcdir)' top_builddir='$(top_builddir)'; OPENBLAS_NUM_THREADS=1; export top_srcdir top_builddir OPENBLAS_NUM_THREADS;

check_PROGRAMS = \
	tests/test_shape \
	tests/test_gauge \
	tests/test_geometry \
	tests/test_stepper \
	tests/test_stability \
	tests/test_continuation \
	tests/test_fold_refine \
	tests/test_dynamics \
	tests/test_equilibrium \
	tests/test_elliptic \
	tests/test_kernel \
	tests/test_quadrature \
	tests/test_meridian \
	tests/test_stokes \
	tests/test_velocity \
	tests/test_tension \
	tests/test_cylinder \
	tests/test_jacobian \
	tests/test_jacobian_analytic \
	tests/test_flow \
	tests/test_spectrum \
	tests/test_pulling \
	tests/test_pulling_neck \
	tests/test_barrier \
	tests/test_barrier_sweep \
	tests/test_saddle \
	tests/test_asymmetry \
	tests/test_state \
	tests/test_resolution \
	tests/test_field \
	tests/test_no_abort
SH_LOG_COMPILER = $(SHELL)
SH_TESTS = \
	tests/test_cli_invocation.sh \
	tests/test_cli_bad_input.sh \
	tests/test_cli_state.sh \
	tests/test_cli_digits.sh \
	tests/test_cli_golden.sh \
	tests/test_cli_layers.sh \
	tests/test_man.sh \
	tests/test_plot.sh \
	tests/test_repl.sh \
	tests/test_watch.sh \
	tests/test_cli_physics.sh \
	tests/test_barrier_threads.sh \
	tests/test_strong_flow.sh \
	tests/test_fold.sh \
	tests/test_accurate_defaults.sh \
	tests/test_field_cli.sh \
	tests/test_contour.sh \
	tests/test_sweep.sh \
	tests/test_pull.sh \
	tests/test_saddle_far.sh \
	tests/test_figures.sh \
	tests/test_faults.sh \
	tests/test_memory.sh \
	tests/test_example.sh \
	tests/test_exports.sh \
	tests/test_doc_examples.sh \
	tests/test_fuzz.sh \
	tests/test_valgrind.sh
TESTS = tests/test_shape tests/test_gauge tests/test_geometry tests/test_stepper tests/test_stability tests/test_continuation \
	tests/test_fold_refine \
	tests/test_dynamics tests/test_equilibrium tests/test_elliptic tests/test_kernel tests/test_quadrature tests/test_meridian \
	tests/test_stokes tests/test_velocity tests/test_tension tests/test_cylinder tests/test_jacobian \
	tests/test_jacobian_analytic tests/test_flow tests/test_spectrum tests/test_pulling tests/test_pulling_neck tests/test_barrier tests/test_barrier_sweep tests/test_saddle tests/test_asymmetry tests/test_state tests/test_resolution tests/test_field tests/test_no_abort $(SH_TESTS)
check_PROGRAMS += tests/bench_equilibrium tests/table_equilibria

# The threaded paths under ThreadSanitizer (configure --enable-tsan; scripts/test runs
# it): the tests that run OpenMP teams (the single layer's and the shape derivative's
# loops over targets, the Jacobian's columns over a team of providers, barrier sweep's
# rates side by side), on two threads.  Archer (OMP_TOOL_LIBRARIES) tells TSan of
# OpenMP's synchronisation; ignore_noninstrumented_modules=1, as LLVM's archer
# documentation recommends, leaves unchecked the libc calls of the uninstrumented
# libraries (libomp, GSL, OpenBLAS): without it, libomp's own worker mutex, set up under
# the runtime's uninstrumented atomics, is reported.  No suppressions: any report fails.
TSAN_TESTS = tests/test_stokes tests/test_velocity tests/test_quadrature tests/test_jacobian \
	tests/test_jacobian_analytic tests/test_dynamics tests/test_flow tests/test_barrier \
	tests/test_barrier_sweep tests/test_barrier_threads.sh
TSAN_ENVIRONMENT = OMP_NUM_THREADS=2 OPENBLAS_NUM_THREADS=1 OMP_TOOL_LIBRARIES='$(ARCHER)' \
	TSAN_OPTIONS='ignore_noninstrumented_modules=1 log_path=$(abs_builddir)/tsan-reports/report'
if TSAN
check-tsan:
	@rm -rf tsan-reports && mkdir tsan-reports
	@st=0; env $(TSAN_ENVIRONMENT) $(MAKE) $(AM_MAKEFLAGS) check TESTS='$(TSAN_TESTS)' || st=1; \
	if env $(TSAN_ENVIRONMENT) ARCHER_OPTIONS=verbose=1 ./tests/test_velocity 2>&1 | \
	    grep -q 'Archer detected OpenMP application with TSan'; then :; else \
	  echo "check-tsan: archer ($(ARCHER)) was not loaded: OpenMP's synchronisation unseen"; st=1; fi; \
	for f in tsan-reports/report.*; do \
	  [ -f "$$f" ] || continue; cat "$$f"; st=1; \
	  echo "check-tsan: ThreadSanitizer's report above ($$f)"; done; \
	exit $$st
else
check-tsan:
	@echo "check-tsan: configure with --enable-tsan for it"; exit 1
endif
.PHONY: check-tsan
# The fault shim of tests/test_faults.sh (LD_PRELOAD), uninstrumented in every build: it
# only passes calls on or fails them.
check_LTLIBRARIES = tests/libfaultshim.la
tests_libfaultshim_la_SOURCES = tests/fault_shim.c
tests_libfaultshim_la_CFLAGS = $(WARN_CFLAGS)
tests_libfaultshim_la_LDFLAGS = -module -avoid-version -shared -rpath /nowhere
tests_libfaultshim_la_LIBADD = -ldl
# The users' first program (docs/library.md), run by tests/test_example.sh: only
# libvesiflow on its link line, GSL's handler untouched.
check_PROGRAMS += docs/examples/equilibrium_spectrum
docs_examples_equilibrium_spectrum_LDADD = libvesiflow.la
tests_test_shape_LDADD = libvesiflow.la
tests_test_gauge_LDADD = libvesiflow.la
tests_test_geometry_LDADD = libvesiflow.la
tests_test_stepper_LDADD = libvesiflow.la
tests_test_stability_LDADD = libvesiflow.la -lgsl $(CBLAS_LIBS)
tests_test_stability_SOURCES = tests/test_stability.c tests/stability_probe.h
tests_bench_integrators_SOURCES = tests/bench_integrators.c tests/stability_probe.h
tests_test_dynamics_LDADD = libvesiflow.la
tests_test_continuation_LDADD = libvesiflow.la -lgsl $(CBLAS_LIBS)
tests_test_equilibrium_LDADD = libvesiflow.la $(GSL_LIBS)
tests_bench_equilibrium_LDADD = libvesiflow.la $(GSL_LIBS)
tests_table_equilibria_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_jacobian_LDADD = libvesiflow.la
tests_test_jacobian_analytic_LDADD = libvesiflow.la
tests_test_flow_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_pulling_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_pulling_neck_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_barrier_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_barrier_sweep_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_saddle_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_fold_refine_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_asymmetry_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_spectrum_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_state_LDADD = libvesiflow.la
tests_test_resolution_LDADD = libvesiflow.la
tests_test_field_LDADD = libvesiflow.la $(GSL_LIBS)
# GSL only for gsl_set_error_handler: the library itself must not need the caller's help
tests_test_no_abort_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_cylinder_LDADD = libvesiflow.la
tests_test_velocity_LDADD = libvesiflow.la
tests_test_tension_LDADD = libvesiflow.la
tests_test_stokes_LDADD = libvesiflow.la
tests_test_meridian_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_kernel_LDADD = libvesiflow.la
tests_test_quadrature_LDADD = libvesiflow.la $(GSL_LIBS)
tests_test_elliptic_LDADD = libvesiflow.la -lgsl $(CBLAS_LIBS)

EXTRA_DIST = src/cli/dashboard.c tests/fuzz build-aux/tap-driver.sh tests/tap.h tests/tap.sh tests/bad_inputs.tsv tests/data tests/golden $(SH_TESTS) scripts .ci README.md .clang-format docs

# Benchmarks (scripts/bench): built on demand, not tests.
EXTRA_PROGRAMS = tests/bench_geometry tests/bench_stokes tests/bench_quadrature \
	tests/bench_integrators
tests_bench_geometry_LDADD = libvesiflow.la
tests_bench_stokes_LDADD = libvesiflow.la -lgsl $(CBLAS_LIBS)
tests_bench_quadrature_LDADD = libvesiflow.la -lgsl $(CBLAS_LIBS)
tests_bench_integrators_LDADD = libvesiflow.la -lgsl $(CBLAS_LIBS)
bench: tests/bench_stokes$(EXEEXT)
	./tests/bench_stokes$(EXEEXT)
.PHONY: bench
CLEANFILES = $(EXTRA_PROGRAMS)
