# The ROS 2 Jazzy PyPI wheels were built in a manylinux container: their exported
# *__rosidl_generator_py targets name /opt/python/cp312-cp312/include/python3.12, which does not
# exist here, and CMake refuses targets with missing include directories. On a full ROS 2 install
# every directory exists and this file changes nothing.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)

function(_juggler_fix_include_dirs target)
  get_target_property(_dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _dirs)
    return()
  endif()
  set(_kept "")
  set(_dropped FALSE)
  foreach(_d IN LISTS _dirs)
    if(EXISTS "${_d}" OR _d MATCHES "^\\$<")
      list(APPEND _kept "${_d}")
    else()
      set(_dropped TRUE)
    endif()
  endforeach()
  if(_dropped)
    list(APPEND _kept ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    list(REMOVE_DUPLICATES _kept)
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endfunction()

# Mend every imported target of the interface packages we depend on (and theirs).
function(_juggler_fix_all_imported_targets)
  get_property(_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
  foreach(_t IN LISTS _targets)
    _juggler_fix_include_dirs(${_t})
  endforeach()
endfunction()
_juggler_fix_all_imported_targets()
