#pragma once
/// @file Umbrella header of lidarloc/geometry: PCA, 3×3 symmetric eigen solver, planes
/// (least squares, RANSAC), lines, circles (Kåsa, geometric, known radius, RANSAC).
#include "lidarloc/geometry/circle.hpp"
#include "lidarloc/geometry/circle_ransac.hpp"
#include "lidarloc/geometry/fit_status.hpp"
#include "lidarloc/geometry/line.hpp"
#include "lidarloc/geometry/line_ransac.hpp"
#include "lidarloc/geometry/pca.hpp"
#include "lidarloc/geometry/plane.hpp"
#include "lidarloc/geometry/plane_ransac.hpp"
#include "lidarloc/geometry/small_linalg.hpp"
#include "lidarloc/geometry/symmetric_eigen.hpp"
