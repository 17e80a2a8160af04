/* vesiflow: umbrella header of libvesiflow.
 *
 * Errors: every function returns a status (vesiflow/status.h) and never aborts the
 * caller, whatever the caller did about GSL's error handler (GSL's default one calls
 * abort()).  The library does not change that handler either, since it is
 * process-wide state: it calls GSL only with inputs GSL accepts (finite numbers,
 * matching sizes, LU factors without a zero pivot) and reports the rest as a status.
 * The one GSL failure no check can foresee is an iteration that does not converge on
 * finite input (the eigenvalue QR of vf_spectrum_compute, the SVD of the least-squares
 * fits), and GSL hands that to its handler too: a program that wants a status there
 * rather than the default abort installs its own handler or calls
 * gsl_set_error_handler_off() (the workbench does).  See docs/library.md. */
#ifndef VESIFLOW_H
#define VESIFLOW_H
#include "vesiflow/barrier.h"
#include "vesiflow/continuation.h"
#include "vesiflow/contour.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/elliptic.h"
#include "vesiflow/equilibrium.h"
#include "vesiflow/field.h"
#include "vesiflow/file.h"
#include "vesiflow/fit.h"
#include "vesiflow/flow.h"
#include "vesiflow/fold.h"
#include "vesiflow/gauge.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/kernel.h"
#include "vesiflow/memory.h"
#include "vesiflow/meridian.h"
#include "vesiflow/newton.h"
#include "vesiflow/pulling.h"
#include "vesiflow/quadrature.h"
#include "vesiflow/resolution.h"
#include "vesiflow/shape.h"
#include "vesiflow/slender.h"
#include "vesiflow/spectrum.h"
#include "vesiflow/state.h"
#include "vesiflow/stationary.h"
#include "vesiflow/status.h"
#include "vesiflow/stepper.h"
#include "vesiflow/tension.h"
#include "vesiflow/velocity.h"
#endif
