#pragma once
// Makes a checkpoint file look as if another build had written it: rewrites the revision it
// records (a root attribute, as io/checkpoint_file.cpp stores it).
#include <hdf5.h>

#include <string>

#include "io/hdf5_handle.hpp"

namespace pbtest {

// The handles close on every path (H5Handle), a failed step included: a failure here throws,
// which GoogleTest reports as the test's failure.
inline void relabel_git_revision(const std::string& path, const char* revision) {
  using pb::io::detail::H5Handle;
  using pb::io::detail::h5_check;
  const H5Handle file(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose, "open " + path);
  h5_check(H5Adelete(file, "git_revision"), "delete git_revision in " + path);
  // As the checkpoint writer stores text.
  const H5Handle type(pb::io::detail::h5_string_type(), H5Tclose, "make a string type");
  const H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "make a scalar space");
  const H5Handle attr(H5Acreate2(file, "git_revision", type, space, H5P_DEFAULT, H5P_DEFAULT),
                      H5Aclose, "create git_revision in " + path);
  h5_check(H5Awrite(attr, type, &revision), "write git_revision in " + path);
}

}  // namespace pbtest
