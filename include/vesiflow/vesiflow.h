/* vesiflow: umbrella header of libvesiflow. */
#ifndef VESIFLOW_H
#define VESIFLOW_H
#include "vesiflow/status.h"
#include "vesiflow/shape.h"
#include "vesiflow/grid.h"
#include "vesiflow/geometry.h"
#include "vesiflow/state.h"
#endif
