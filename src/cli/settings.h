/* vesiflow workbench: the settings table that `set`, `show`, `print`, `help set`, the
 * completion and --list-settings read (settings.c). */
#ifndef VF_SETTINGS_H
#define VF_SETTINGS_H

#include "session.h"

typedef enum {
  VF_SETTING_NUMBER,  /* a real number (some also take words: grading auto, neck off) */
  VF_SETTING_INTEGER, /* an integer */
  VF_SETTING_WORD,    /* one of `words` */
  VF_SETTING_ON_OFF,  /* on or off */
  VF_SETTING_TEXT     /* a free word or file name */
} vf_setting_kind;

typedef struct vf_setting {
  const char *name;
  vf_setting_kind kind;
  const char *values;       /* the values it takes, for help: "0 < X < 1", "a|R0" */
  const char *const *words; /* the words among them (completion), NULL-terminated, or NULL */
  const char *fallback;     /* the default, as text */
  const char *unit;         /* "" for none; "@" stands for the length unit (a or R0) */
  const char *help;         /* one line */
  /* parse, check and store `value`: CMD_OK, or CMD_ERROR (CMD_NUMERIC) after an error
   * that names `label`, the setting and the value as typed */
  int (*set)(struct vf_session *s, vf_scene *scene, const char *value, const char *label);
  /* the text of `show` (NULL: the number's): 1, or -1 after an error */
  int (*show)(struct vf_session *s, const vf_scene *scene, char *buf, size_t n);
  /* the number of `print` (NULL: not numeric): 1, or -1 after an error */
  int (*number)(struct vf_session *s, const vf_scene *scene, double *x);
} vf_setting;

/* The i-th setting, or NULL past the end. */
const vf_setting *setting_at(int i);
const vf_setting *setting_find(const char *name);
/* The i-th setting's name, or NULL past the end. */
const char *setting_name(int i);
/* The i-th name `show` knows (the computed names, then the settings), or NULL. */
const char *show_name(int i);
/* "rate, tol, ...": every setting's name, into buf. */
void setting_names_list(char *buf, size_t n);
/* The setting's unit in the scene's units ("" for none). */
void setting_unit(const vf_setting *st, const vf_scene *scene, char *buf, size_t n);
/* set NAME VALUE: the setter of NAME; an error for a computed or unknown name. */
int setting_set(struct vf_session *s, vf_scene *scene, const char *name, const char *value,
                const char *label);
/* The text `show` prints for the setting into buf: 1, or -1 after an error. */
int setting_show(struct vf_session *s, const vf_scene *scene, const vf_setting *st, char *buf,
                 size_t n);
/* The number of setting NAME: 1, 0 when NAME is no setting or not numeric, -1 after an
 * error. */
int setting_number(struct vf_session *s, const vf_scene *scene, const char *name, double *x);

#endif
