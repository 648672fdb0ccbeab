# Included by the interface packages in interfaces/ after rosidl_generate_interfaces().
#
# The PyPI wheels' <pkg>::<pkg>__rosidl_generator_py imported targets carry the include
# directories of the machine that built the wheels (its Python and NumPy headers), which
# stops CMake's generate step. Replace the ones missing here with the local Python and NumPy
# include directories (rosidl_generator_py has found both by now). Directories that exist
# are kept, so this changes nothing in a regular ROS 2 installation.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
get_property(_imported_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _imported_targets)
  if(NOT _target MATCHES "__rosidl_generator_py$")
    continue()
  endif()
  get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _dirs)
    continue()
  endif()
  set(_fixed)
  set(_missing FALSE)
  foreach(_dir IN LISTS _dirs)
    if(EXISTS "${_dir}")
      list(APPEND _fixed "${_dir}")
    else()
      set(_missing TRUE)
    endif()
  endforeach()
  if(_missing)
    list(APPEND _fixed ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    list(REMOVE_DUPLICATES _fixed)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
  endif()
endforeach()
