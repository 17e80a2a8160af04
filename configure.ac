AC_PREREQ([2.69])
AC_INIT([vesiflow], [0.1.0], [], [vesiflow])
AC_CONFIG_SRCDIR([src/core/shape.c])
AC_CONFIG_AUX_DIR([build-aux])
AC_CONFIG_MACRO_DIR([m4])
AC_CONFIG_HEADERS([config.h])
AM_INIT_AUTOMAKE([foreign subdir-objects -Wall -Werror])
AM_SILENT_RULES([yes])
dnl ThreadSanitizer over the threaded paths, used by CI for one build (make check-tsan).
dnl OpenMP's own synchronisation is invisible to TSan in an uninstrumented runtime; LLVM's
dnl OpenMP runtime (libomp) reports it through OMPT to its archer tool, which tells TSan.
dnl So this build wants clang and libomp (GCC's libgomp has no such tool).
AC_ARG_ENABLE([tsan],
  [AS_HELP_STRING([--enable-tsan], [build with ThreadSanitizer (clang, LLVM's OpenMP runtime and its archer tool; default compiler clang)])],
  [], [enable_tsan=no])
AS_IF([test "x$enable_tsan" = xyes && test -z "$CC"],
  [AC_CHECK_PROG([vf_clang], [clang], [clang])
   AS_IF([test -n "$vf_clang"], [CC=$vf_clang])])
AC_PROG_CC
AM_PROG_AR
LT_INIT
PKG_PROG_PKG_CONFIG

dnl C11, warnings on
AC_MSG_CHECKING([whether $CC accepts -std=c11])
save_CFLAGS=$CFLAGS
CFLAGS="$CFLAGS -std=c11"
AC_COMPILE_IFELSE([AC_LANG_PROGRAM([], [])], [AC_MSG_RESULT([yes])],
  [AC_MSG_RESULT([no]); CFLAGS=$save_CFLAGS])
WARN_CFLAGS="-Wall -Wextra"
AC_SUBST([WARN_CFLAGS])
dnl the library and the program, clean of these too (the tests are not held to them)
STRICT_CFLAGS="-Wshadow -Wmissing-prototypes"
AC_SUBST([STRICT_CFLAGS])
dnl the library's dynamic symbols: the public API only (VF_EXPORT, vesiflow/export.h)
AC_MSG_CHECKING([whether $CC accepts -fvisibility=hidden])
save_CFLAGS=$CFLAGS
CFLAGS="$CFLAGS -fvisibility=hidden -Werror"
AC_COMPILE_IFELSE([AC_LANG_PROGRAM([[__attribute__((visibility("default"))) int f(void);]], [])],
  [VISIBILITY_CFLAGS="-fvisibility=hidden"; AC_MSG_RESULT([yes])],
  [VISIBILITY_CFLAGS=""; AC_MSG_RESULT([no])])
CFLAGS=$save_CFLAGS
AC_SUBST([VISIBILITY_CFLAGS])

dnl Sanitizers (ASan + UBSan), used by CI for one build
AC_ARG_ENABLE([sanitizers],
  [AS_HELP_STRING([--enable-sanitizers], [build with AddressSanitizer and UndefinedBehaviorSanitizer])],
  [], [enable_sanitizers=no])
SANITIZER_FLAGS=""
AS_IF([test "x$enable_sanitizers" = xyes],
  [SANITIZER_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"])
AS_IF([test "x$enable_tsan" = xyes], [
  AS_IF([test "x$enable_sanitizers" = xyes],
    [AC_MSG_ERROR([--enable-tsan and --enable-sanitizers exclude each other (ThreadSanitizer and AddressSanitizer): configure two builds])])
  SANITIZER_FLAGS="-fsanitize=thread -fno-omit-frame-pointer"
  AC_MSG_CHECKING([whether $CC builds with -fsanitize=thread])
  save_CFLAGS=$CFLAGS
  save_LDFLAGS=$LDFLAGS
  CFLAGS="$CFLAGS $SANITIZER_FLAGS"
  LDFLAGS="$LDFLAGS $SANITIZER_FLAGS"
  AC_LINK_IFELSE([AC_LANG_PROGRAM([], [])], [AC_MSG_RESULT([yes])],
    [AC_MSG_RESULT([no])
     AC_MSG_ERROR([--enable-tsan: $CC cannot link -fsanitize=thread (clang's runtime: Debian libclang-rt-14-dev)])])
  CFLAGS=$save_CFLAGS
  LDFLAGS=$save_LDFLAGS])
AC_SUBST([SANITIZER_FLAGS])
AM_CONDITIONAL([SANITIZERS], [test "x$enable_sanitizers" = xyes])

dnl libm
AC_SEARCH_LIBS([cos], [m])

dnl GSL; its .pc names -lgslcblas, so with OpenBLAS name GSL and the CBLAS explicitly
PKG_CHECK_MODULES([GSL], [gsl >= 2.5])
AC_ARG_WITH([openblas],
  [AS_HELP_STRING([--without-openblas], [use gslcblas instead of OpenBLAS under GSL])],
  [], [with_openblas=check])
CBLAS_LIBS="-lgslcblas"
CBLAS_NAME="gslcblas"
AS_IF([test "x$with_openblas" != xno],
  [PKG_CHECK_MODULES([OPENBLAS], [openblas], [CBLAS_LIBS="$OPENBLAS_LIBS"; CBLAS_NAME="openblas"],
    [AC_CHECK_LIB([openblas], [cblas_dgemm], [CBLAS_LIBS="-lopenblas"; CBLAS_NAME="openblas"])])])
dnl pkg-config's flags kept (its -L paths), gslcblas replaced by the CBLAS chosen
GSL_LIBS="`echo "$GSL_LIBS" | sed 's/-lgslcblas//g'` $CBLAS_LIBS"
dnl OpenBLAS's own threads spin against OpenMP's: the program keeps it serial
save_LIBS=$LIBS
LIBS="$CBLAS_LIBS $LIBS"
AC_CHECK_FUNCS([openblas_set_num_threads])
dnl LAPACK's blocked pivoted QR for the tension solve (OpenBLAS carries LAPACK); GSL's
dnl unblocked QRPT otherwise
AC_CHECK_FUNCS([dgeqp3_ dormqr_ dtrcon_])
LIBS=$save_LIBS
AC_SUBST([CBLAS_LIBS])
AC_DEFINE_UNQUOTED([VF_CBLAS_NAME], ["$CBLAS_NAME"], [CBLAS under GSL])

dnl OpenMP (optional)
AC_OPENMP
AC_SUBST([OPENMP_CFLAGS])
dnl The TSan build: LLVM's OpenMP runtime, and archer beside it (ARCHER: its path, for
dnl OMP_TOOL_LIBRARIES in make check-tsan)
AC_ARG_VAR([ARCHER], [LLVM's OpenMP race-detection tool libarcher.so, for --enable-tsan (default: beside the compiler's OpenMP runtime)])
AS_IF([test "x$enable_tsan" = xyes], [
  AS_IF([test -z "$OPENMP_CFLAGS"],
    [AC_MSG_ERROR([--enable-tsan: $CC has no OpenMP (clang's runtime: Debian libomp-14-dev)])])
  AC_MSG_CHECKING([whether the OpenMP runtime is LLVM's libomp])
  save_CFLAGS=$CFLAGS
  CFLAGS="$CFLAGS $OPENMP_CFLAGS"
  AC_LINK_IFELSE([AC_LANG_PROGRAM([[int __kmpc_global_thread_num(void *);]],
      [[return __kmpc_global_thread_num(0) < 0;]])], [AC_MSG_RESULT([yes])],
    [AC_MSG_RESULT([no])
     AC_MSG_ERROR([--enable-tsan: the OpenMP runtime of $CC is not LLVM's libomp (ThreadSanitizer cannot see libgomp's synchronisation): use CC=clang with libomp (Debian clang, libomp-14-dev)])])
  CFLAGS=$save_CFLAGS
  AC_MSG_CHECKING([for libarcher.so])
  AS_IF([test -z "$ARCHER"], [
    dnl clang's resource directory is LIBDIR/clang/VERSION; libomp and archer are in LIBDIR
    archer_dir=`$CC -print-resource-dir 2>/dev/null`
    AS_IF([test -n "$archer_dir" && test -f "$archer_dir/../../libarcher.so"],
      [ARCHER=`cd "$archer_dir/../.." && pwd`/libarcher.so],
      [archer_file=`$CC -print-file-name=libarcher.so 2>/dev/null`
       AS_CASE([$archer_file], [/*], [test -f "$archer_file" && ARCHER=$archer_file])])])
  AS_IF([test -n "$ARCHER" && test -f "$ARCHER"], [AC_MSG_RESULT([$ARCHER])],
    [AC_MSG_RESULT([no])
     AC_MSG_ERROR([--enable-tsan: libarcher.so not found beside $CC's OpenMP runtime (Debian libomp-14-dev; or ARCHER=PATH)])])])
AM_CONDITIONAL([TSAN], [test "x$enable_tsan" = xyes])

dnl readline: pkg-config first, then a library check; kept out of the core's link line
PKG_CHECK_MODULES([READLINE], [readline], [have_readline=yes],
  [AC_CHECK_LIB([readline], [readline], [READLINE_LIBS="-lreadline"; have_readline=yes],
    [have_readline=no])])
AS_IF([test "x$have_readline" = xyes], [AC_DEFINE([HAVE_READLINE], [1], [GNU readline])])

dnl ncursesw, falling back to ncurses
PKG_CHECK_MODULES([CURSES], [ncursesw], [have_curses=yes; AC_DEFINE([HAVE_NCURSESW], [1], [ncursesw])],
  [PKG_CHECK_MODULES([CURSES], [ncurses], [have_curses=yes], [have_curses=no])])
AS_IF([test "x$have_curses" = xyes], [AC_DEFINE([HAVE_CURSES], [1], [curses])])
AM_CONDITIONAL([HAVE_CURSES], [test "x$have_curses" = xyes])

AC_CONFIG_FILES([Makefile vesiflow.pc])
AC_OUTPUT
AC_MSG_NOTICE([CBLAS: $CBLAS_NAME; OpenMP: ${OPENMP_CFLAGS:-none}; readline: $have_readline; curses: $have_curses; sanitizers: $enable_sanitizers; tsan: $enable_tsan])
