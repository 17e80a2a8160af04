/* Minimal TAP producer for the unit tests (automake tap-driver.sh). */
#ifndef VF_TAP_H
#define VF_TAP_H
#include <math.h>
#include <stdio.h>

static int tap_count = 0, tap_failed = 0;

static void tap_ok(int cond, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
#include <stdarg.h>
static void tap_ok(int cond, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  printf("%s %d - ", cond ? "ok" : "not ok", ++tap_count);
  vprintf(fmt, ap);
  printf("\n");
  va_end(ap);
  if (!cond) ++tap_failed;
  fflush(stdout);
}

/* |got - want| <= tol * max(1, |want|) with the numbers in the message. */
#define TAP_CLOSE(got, want, tol, what)                                                            \
  do {                                                                                             \
    double g_ = (got), w_ = (want), t_ = (tol);                                                    \
    double e_ = fabs(g_ - w_) / (fabs(w_) > 1.0 ? fabs(w_) : 1.0);                                 \
    tap_ok(isfinite(g_) && e_ <= t_, "%s: got %.17g want %.17g err %.3g tol %.3g", what, g_, w_,   \
           e_, t_);                                                                                \
  } while (0)

static int tap_done(void) {
  printf("1..%d\n", tap_count);
  return tap_failed ? 1 : 0;
}
#endif
