# OpenColorIO 2 as the target OpenColorIO::OpenColorIO: its CMake package where one is
# found, else its pkg-config file. Debian 12 installs OpenColorIOConfig.cmake into
# /usr/share/cmake itself, where find_package does not look (and whose prefix it would
# compute wrongly), so there the .pc file is what works.
if(NOT TARGET OpenColorIO::OpenColorIO)
  find_package(OpenColorIO 2 CONFIG QUIET)
endif()
if(NOT TARGET OpenColorIO::OpenColorIO)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CLSHADE_OCIO REQUIRED IMPORTED_TARGET OpenColorIO>=2)
  add_library(OpenColorIO::OpenColorIO INTERFACE IMPORTED)
  set_target_properties(OpenColorIO::OpenColorIO PROPERTIES INTERFACE_LINK_LIBRARIES PkgConfig::CLSHADE_OCIO)
endif()
