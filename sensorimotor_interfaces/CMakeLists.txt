cmake_minimum_required(VERSION 3.16)
project(sensorimotor_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)

# One line per interface: add the file here (and its package to DEPENDENCIES and package.xml
# if it uses a message package not yet listed).
set(INTERFACE_FILES
  "msg/Sdr.msg"
  "msg/MuscleStates.msg"
  "msg/MuscleCommand.msg"
  "msg/ArmGuidance.msg"
  "msg/ArmPrediction.msg"
  "msg/WalkCommand.msg"
  "msg/LandmarkIdentities.msg"
  "msg/DockingState.msg"
  "msg/DockingEstimate.msg"
  "msg/NavRecord.msg"
  "msg/NavAnomaly.msg"
  "msg/NavRetrieval.msg"
  "msg/ImageCategory.msg"
  "msg/WorldObject.msg"
  "msg/RouteLandmark.msg"
  "msg/WorldInfo.msg"
  "srv/ResetTrial.srv"
  "srv/SaveModel.srv"
  "srv/LoadModel.srv"
)

set(INTERFACE_DEPENDENCIES
  builtin_interfaces
  std_msgs
  geometry_msgs
  diagnostic_msgs
)

foreach(dependency IN LISTS INTERFACE_DEPENDENCIES)
  find_package(${dependency} REQUIRED)
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  ${INTERFACE_FILES}
  DEPENDENCIES ${INTERFACE_DEPENDENCIES}
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
