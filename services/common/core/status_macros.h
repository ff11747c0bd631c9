#pragma once
// Status helpers used across the cell (Debian's abseil has no macros for this).
//
//   CELL_RETURN_IF_ERROR(expr);            returns the absl::Status of expr when it is not OK
//   CELL_ASSIGN_OR_RETURN(lhs, expr);      lhs = *expr for an absl::StatusOr, or returns its error
//   CELL_DEMAND(cond);                     programmer-error invariant, always on: aborts loudly
//
// Never use CELL_DEMAND on anything that came from the network, a file or the robot.

#include <cstdio>
#include <cstdlib>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define CELL_INTERNAL_CONCAT_IMPL(a, b) a##b
#define CELL_INTERNAL_CONCAT(a, b) CELL_INTERNAL_CONCAT_IMPL(a, b)

#define CELL_RETURN_IF_ERROR(expr)               \
  do {                                           \
    const ::absl::Status cell_status_ = (expr);  \
    if (!cell_status_.ok()) return cell_status_; \
  } while (false)

#define CELL_INTERNAL_ASSIGN_OR_RETURN(tmp, lhs, expr) \
  auto tmp = (expr);                                   \
  if (!tmp.ok()) return std::move(tmp).status();       \
  lhs = std::move(tmp).value()

#define CELL_ASSIGN_OR_RETURN(lhs, expr) \
  CELL_INTERNAL_ASSIGN_OR_RETURN(CELL_INTERNAL_CONCAT(cell_statusor_, __LINE__), lhs, expr)

#define CELL_DEMAND(cond)                                                               \
  do {                                                                                  \
    if (!(cond)) {                                                                      \
      std::fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                     \
    }                                                                                   \
  } while (false)
