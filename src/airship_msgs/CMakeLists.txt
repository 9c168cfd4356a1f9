cmake_minimum_required(VERSION 3.20)
project(airship_msgs)

# The ROS wheels install their CMake packages under the environment's prefix (share/<pkg>/cmake);
# ament finds typesupports through AMENT_PREFIX_PATH. Both are the prefix of this interpreter.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.prefix)"
                OUTPUT_VARIABLE environment_prefix OUTPUT_STRIP_TRAILING_WHITESPACE)
list(APPEND CMAKE_PREFIX_PATH "${environment_prefix}")
if(NOT DEFINED ENV{AMENT_PREFIX_PATH})
  set(ENV{AMENT_PREFIX_PATH} "${environment_prefix}")
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# The message wheels export their Python generator targets with the include directories of the
# machine that built them (/opt/python/...): point them at this interpreter and its numpy.
get_property(imported_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(target IN LISTS imported_targets)
  if(target MATCHES "__rosidl_generator_py$")
    set_target_properties(${target} PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ActuatorCommand.msg"
  "msg/LumpedUncertainty.msg"
  "msg/ControllerState.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

# The contract (topic names, QoS, frames, conversions) ships in the same Python package as the
# generated messages, so that the interface is defined in one place.
file(GLOB contract_modules "${CMAKE_CURRENT_SOURCE_DIR}/python/*.py")
install(FILES ${contract_modules}
        DESTINATION "${PYTHON_INSTALL_DIR}/${PROJECT_NAME}")

ament_package()
