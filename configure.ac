AC_PREREQ([2.69])
AC_INIT([vesiflow], [0.1.0], [], [vesiflow])
AC_CONFIG_SRCDIR([src/core/shape.c])
AC_CONFIG_AUX_DIR([build-aux])
AC_CONFIG_MACRO_DIR([m4])
AC_CONFIG_HEADERS([config.h])
AM_INIT_AUTOMAKE([foreign subdir-objects -Wall -Werror])
AM_SILENT_RULES([yes])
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

dnl Sanitizers (ASan + UBSan), used by CI for one build
AC_ARG_ENABLE([sanitizers],
  [AS_HELP_STRING([--enable-sanitizers], [build with AddressSanitizer and UndefinedBehaviorSanitizer])],
  [], [enable_sanitizers=no])
SANITIZER_FLAGS=""
AS_IF([test "x$enable_sanitizers" = xyes],
  [SANITIZER_FLAGS="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"])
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
AC_MSG_NOTICE([CBLAS: $CBLAS_NAME; OpenMP: ${OPENMP_CFLAGS:-none}; readline: $have_readline; curses: $have_curses; sanitizers: $enable_sanitizers])
