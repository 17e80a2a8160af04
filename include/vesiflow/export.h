/* vesiflow: the mark of the public API.
 *
 * libvesiflow is built with -fvisibility=hidden: only the declarations marked
 * VF_EXPORT (those of the public headers) are in its dynamic symbol table; the
 * library's internal functions (vf__*, the *_impl.h helpers) are not. */
#ifndef VESIFLOW_EXPORT_H
#define VESIFLOW_EXPORT_H

#if defined(__GNUC__) || defined(__clang__)
#define VF_EXPORT __attribute__((visibility("default")))
#else
#define VF_EXPORT
#endif

#endif
