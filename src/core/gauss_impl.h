/* vesiflow (internal): the 8-point Gauss-Legendre rule on [-1, 1], shared by the
 * arc-length and profile integrals of shape.c and gauge.c. */
#ifndef VESIFLOW_GAUSS_IMPL_H
#define VESIFLOW_GAUSS_IMPL_H

static const double gauss_x[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                  -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                  0.7966664774136267,  0.9602898564975363};
static const double gauss_w[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                  0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                  0.2223810344533745, 0.1012285362903763};

#endif
