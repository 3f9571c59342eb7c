# Finds the four OpenCV component libraries Articula uses (core, imgproc,
# imgcodecs, calib3d) from their Debian -dev packages. Debian ships
# OpenCVConfig.cmake only in the libopencv-dev metapackage, which drags in
# VTK, Qt and a dozen unused modules; this keeps the install small.
# Defines imported targets OpenCV::core, OpenCV::imgproc, OpenCV::imgcodecs,
# OpenCV::calib3d.
find_path(OpenCVParts_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
set(_ocv_parts core imgproc imgcodecs calib3d)
set(_ocv_vars OpenCVParts_INCLUDE_DIR)
foreach(part IN LISTS _ocv_parts)
  find_library(OpenCVParts_${part}_LIBRARY NAMES opencv_${part})
  list(APPEND _ocv_vars OpenCVParts_${part}_LIBRARY)
endforeach()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(OpenCVParts REQUIRED_VARS ${_ocv_vars})
if(OpenCVParts_FOUND)
  foreach(part IN LISTS _ocv_parts)
    if(NOT TARGET OpenCV::${part})
      add_library(OpenCV::${part} UNKNOWN IMPORTED)
      set_target_properties(OpenCV::${part} PROPERTIES
        IMPORTED_LOCATION "${OpenCVParts_${part}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${OpenCVParts_INCLUDE_DIR}")
    endif()
  endforeach()
endif()
