# dd_postproc: angles from particle snapshots (HDF5 run file, LIGGGHTS dumps) and photos; CLI dem-angles.
find_library(DD_OPENCV_CORE opencv_core REQUIRED)
find_library(DD_OPENCV_IMGPROC opencv_imgproc REQUIRED)
find_library(DD_OPENCV_IMGCODECS opencv_imgcodecs REQUIRED)
find_library(DD_OPENCV_CALIB3D opencv_calib3d REQUIRED)
find_path(DD_OPENCV_INCLUDE opencv2/core.hpp PATHS /usr/include/opencv4 REQUIRED)

add_library(dd_postproc STATIC
  errors.cpp
  fit/line_fit.cpp
  particles/particle_profiles.cpp
  particles/synthetic_heap.cpp
  drawdown/drawdown_fit.cpp
  io/run_file.cpp
  io/liggghts_dump.cpp
  io/case_geometry.cpp
  io/atomic_write.cpp
  image/image_io.cpp
  image/calibration.cpp
  image/segmentation.cpp
  image/photo_profiles.cpp
  image/annotate.cpp
  image/synthetic_photo.cpp
  image/render_snapshot.cpp
  roi/surface_roi.cpp
  roi/drum.cpp
  batch/measure.cpp
  batch/table.cpp
)
target_include_directories(dd_postproc PUBLIC ${PROJECT_SOURCE_DIR} ${DD_OPENCV_INCLUDE} ${HDF5_INCLUDE_DIRS})
target_link_libraries(dd_postproc
  PUBLIC dd_solver Eigen3::Eigen ${DD_OPENCV_CORE} ${DD_OPENCV_IMGPROC}
  PRIVATE ${DD_OPENCV_IMGCODECS} ${DD_OPENCV_CALIB3D} ${HDF5_C_LIBRARIES} tomlplusplus::tomlplusplus)
target_compile_definitions(dd_postproc PRIVATE ${HDF5_C_DEFINITIONS})

add_executable(dem-angles apps/dem_angles_main.cpp)
target_link_libraries(dem-angles PRIVATE dd_postproc CLI11::CLI11)
