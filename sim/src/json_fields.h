// The scene loader's and the manifest reader's names for the strict JSON reader
// (core/util/json_fields.h), and the one reading core does not offer: an Eigen 3-vector.
#pragma once

#include <Eigen/Core>
#include <string>

#include "evtraj/core/util/json_fields.h"

namespace evtraj::scene::detail {

using Fields = JsonFields;
using ::evtraj::AnyFinite;
using ::evtraj::AtLeast;
using ::evtraj::Between;
using ::evtraj::Interval;
using ::evtraj::ParseJsonText;
using ::evtraj::Positive;

inline Eigen::Vector3d Vector3(Fields& f, const std::string& key, Interval range,
                               const std::string& what) {
  const auto v = f.Numbers(key, 3, range, what);
  return {v[0], v[1], v[2]};
}

}  // namespace evtraj::scene::detail
