/* vesiflow: umbrella header of libvesiflow. */
#ifndef VESIFLOW_H
#define VESIFLOW_H
#include "vesiflow/continuation.h"
#include "vesiflow/dynamics.h"
#include "vesiflow/elliptic.h"
#include "vesiflow/equilibrium.h"
#include "vesiflow/flow.h"
#include "vesiflow/gauge.h"
#include "vesiflow/geometry.h"
#include "vesiflow/grid.h"
#include "vesiflow/kernel.h"
#include "vesiflow/meridian.h"
#include "vesiflow/pulling.h"
#include "vesiflow/quadrature.h"
#include "vesiflow/shape.h"
#include "vesiflow/spectrum.h"
#include "vesiflow/state.h"
#include "vesiflow/stationary.h"
#include "vesiflow/status.h"
#include "vesiflow/stepper.h"
#include "vesiflow/tension.h"
#include "vesiflow/velocity.h"
#endif
