add_library(gloam_io STATIC exr.cc png.cc)
gloam_module(gloam_io)
target_link_libraries(gloam_io PUBLIC gloam_core PRIVATE OpenEXR::OpenEXR OpenImageIO::OpenImageIO)

# Debian 12's OpenImageIO 2.4 CMake config lists /usr/include/opencv4 as an include folder of
# OpenImageIO::OpenImageIO without depending on libopencv-dev; CMake refuses non-existent include
# folders of imported targets. OpenImageIO's own headers do not need OpenCV, so drop the entry when
# the folder is absent. (Its config also checks for the tools in Debian's openimageio-tools.)
if(TARGET OpenImageIO::OpenImageIO)
  foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
    get_target_property(_dirs OpenImageIO::OpenImageIO ${_prop})
    if(_dirs)
      set(_kept "")
      foreach(_d IN LISTS _dirs)
        if(EXISTS "${_d}" OR _d MATCHES "^\\$<")
          list(APPEND _kept "${_d}")
        endif()
      endforeach()
      set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${_prop} "${_kept}")
    endif()
  endforeach()
endif()
