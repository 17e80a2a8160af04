/* vesiflow workbench: `print EXPR`, a small recursive-descent calculator.
 *
 *   expr   := term (('+' | '-') term)*
 *   term   := unary (('*' | '/') unary)*
 *   unary  := ('+' | '-') unary | power
 *   power  := atom ('^' unary)?            (right associative: 2^3^2 = 2^9)
 *   atom   := NUMBER | NAME | FUNC '(' expr ')' | '(' expr ')'
 * NAME is an observable or setting of `show`, or pi. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "expr.h"

#include "args.h"
#include "diagnostics.h"
#include "session.h"
#include "settings.h"
#include "values.h"

typedef struct {
  vf_session *s;
  const vf_scene *scene;
  const char *p;
  int depth;
} ex_t;

static int ex_expr(ex_t *e, double *out);

static void skip(ex_t *e) {
  while (*e->p == ' ' || *e->p == '\t') ++e->p;
}

static int ex_atom(ex_t *e, double *out) {
  skip(e);
  if (++e->depth > 200) return cli_error(e->s, "expression nested too deeply"), -1;
  const char *start = e->p;
  if (*e->p == '(') {
    ++e->p;
    if (ex_expr(e, out) < 0) return -1;
    skip(e);
    if (*e->p != ')') return cli_error(e->s, "expected ')' at '%.20s'", e->p), -1;
    ++e->p;
    --e->depth;
    return 0;
  }
  if (isdigit((unsigned char)*e->p) || *e->p == '.') {
    /* A number: digits, '.', exponent. */
    const char *q = e->p;
    while (isdigit((unsigned char)*q) || *q == '.') ++q;
    if ((*q == 'e' || *q == 'E') &&
        (isdigit((unsigned char)q[1]) ||
         ((q[1] == '+' || q[1] == '-') && isdigit((unsigned char)q[2])))) {
      q += 2;
      while (isdigit((unsigned char)*q)) ++q;
    }
    char tok[64];
    size_t n = (size_t)(q - start);
    if (n >= sizeof tok) return cli_error(e->s, "number too long: '%.20s...'", start), -1;
    memcpy(tok, start, n);
    tok[n] = 0;
    const char *why;
    if (!parse_number(tok, out, &why)) return cli_error(e->s, "'%s': %s", tok, why), -1;
    e->p = q;
    --e->depth;
    return 0;
  }
  if (isalpha((unsigned char)*e->p) || *e->p == '_') {
    const char *q = e->p;
    while (isalnum((unsigned char)*q) || *q == '_') ++q;
    char name[32];
    size_t n = (size_t)(q - start);
    if (n >= sizeof name) return cli_error(e->s, "unknown name '%.20s...'", start), -1;
    memcpy(name, start, n);
    name[n] = 0;
    e->p = q;
    skip(e);
    static const struct {
      const char *name;
      double (*f)(double);
    } funcs[] = {{"sqrt", sqrt}, {"exp", exp}, {"log", log}, {"sin", sin},
                 {"cos", cos},   {"tan", tan}, {"abs", fabs}};
    for (size_t i = 0; i < sizeof funcs / sizeof *funcs; ++i)
      if (strcmp(name, funcs[i].name) == 0) {
        if (*e->p != '(') return cli_error(e->s, "%s: expected '('", name), -1;
        double x;
        if (ex_atom(e, &x) < 0) return -1;
        if ((i == 0 && x < 0) || (i == 2 && x <= 0))
          return cli_error(e->s, "%s(%.10g): outside its domain", name, x), -1;
        *out = funcs[i].f(x);
        --e->depth;
        return 0;
      }
    if (strcmp(name, "pi") == 0) {
      *out = M_PI;
      --e->depth;
      return 0;
    }
    int r = setting_number(e->s, e->scene, name, out);
    if (r == 0) r = scene_value(e->s, e->scene, name, out);
    if (r < 0) return -1;
    if (r == 0) {
      for (int i = 0; show_name(i); ++i)
        if (strcmp(name, show_name(i)) == 0)
          return cli_error(e->s, "'%s' is not a number (use show %s)", name, name), -1;
      return cli_error(e->s, "unknown name '%s'", name), -1;
    }
    --e->depth;
    return 0;
  }
  if (!*e->p) return cli_error(e->s, "unexpected end of expression"), -1;
  return cli_error(e->s, "unexpected '%c'", *e->p), -1;
}

static int ex_unary(ex_t *e, double *out);

static int ex_power(ex_t *e, double *out) {
  if (ex_atom(e, out) < 0) return -1;
  skip(e);
  if (*e->p == '^') {
    ++e->p;
    double y;
    if (ex_unary(e, &y) < 0) return -1;
    *out = pow(*out, y);
  }
  return 0;
}

static int ex_unary(ex_t *e, double *out) {
  skip(e);
  if (*e->p == '-' || *e->p == '+') {
    char c = *e->p++;
    if (++e->depth > 200) return cli_error(e->s, "expression nested too deeply"), -1;
    if (ex_unary(e, out) < 0) return -1;
    --e->depth;
    if (c == '-') *out = -*out;
    return 0;
  }
  return ex_power(e, out);
}

static int ex_term(ex_t *e, double *out) {
  if (ex_unary(e, out) < 0) return -1;
  for (;;) {
    skip(e);
    char c = *e->p;
    if (c != '*' && c != '/') return 0;
    ++e->p;
    double y;
    if (ex_unary(e, &y) < 0) return -1;
    if (c == '/' && y == 0.0) return cli_error(e->s, "division by zero"), -1;
    *out = c == '*' ? *out * y : *out / y;
  }
}

static int ex_expr(ex_t *e, double *out) {
  if (ex_term(e, out) < 0) return -1;
  for (;;) {
    skip(e);
    char c = *e->p;
    if (c != '+' && c != '-') return 0;
    ++e->p;
    double y;
    if (ex_term(e, &y) < 0) return -1;
    *out = c == '+' ? *out + y : *out - y;
  }
}

int expr_eval(vf_session *s, const vf_scene *scene, const char *text, double *out) {
  ex_t e = {s, scene, text, 0};
  double x;
  if (ex_expr(&e, &x) < 0) return -1;
  skip(&e);
  if (*e.p) return cli_error(s, "unexpected '%.20s' after the expression", e.p), -1;
  if (!isfinite(x)) return cli_error(s, "the result is not finite"), -1;
  *out = x == 0.0 ? 0.0 : x;
  return 0;
}
