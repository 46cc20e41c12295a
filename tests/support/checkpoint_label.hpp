#pragma once
// Makes a checkpoint file look as if another build had written it: rewrites the revision it
// records (a root attribute, as io/checkpoint_file.cpp stores it).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <string>

#include "io/hdf5_handle.hpp"

namespace pbtest {

inline void relabel_git_revision(const std::string& path, const char* revision) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0) << path;
  ASSERT_GE(H5Adelete(file, "git_revision"), 0);
  const hid_t type = pb::io::detail::h5_string_type();  // as the checkpoint writer stores text
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(file, "git_revision", type, space, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(H5Awrite(attr, type, &revision), 0);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
  H5Fclose(file);
}

}  // namespace pbtest
