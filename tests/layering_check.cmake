# Checks the dependency rule of DESIGN §2 on #include lines (the link lines enforce it for symbols):
#   rt/       may include only rt/ (and system headers)
#   src/core/ may include only core/
#   drivers/  may include rt/, core/, drivers/
#   mission/  may include core/, mission/  (never rt/, drivers/, config/ or other src/ glue)
# Run: cmake -DROOT=<repo> -P tests/layering_check.cmake
set(rules
  "rt|rt/"
  "src/core|core/"
  "drivers|rt/,core/,drivers/"
  "mission|core/,mission/")
set(project_prefixes "rt/" "core/" "drivers/" "mission/" "config/" "sim/" "telemetry/" "ground/" "app/" "programs/" "cli/" "wire/" "mission_app/")
set(violations "")
foreach(rule IN LISTS rules)
  string(REPLACE "|" ";" parts "${rule}")
  string(REPLACE "," ";" parts "${parts}")
  list(GET parts 0 folder)
  list(SUBLIST parts 1 -1 allowed)
  string(REPLACE ";" "|" allowed_regex "${allowed}")
  file(GLOB_RECURSE files "${ROOT}/${folder}/*.hpp" "${ROOT}/${folder}/*.cpp" "${ROOT}/${folder}/*.h")
  foreach(f IN LISTS files)
    file(STRINGS "${f}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]+)\".*" "\\1" header "${line}")
      set(is_project FALSE)
      foreach(prefix IN LISTS project_prefixes)
        string(FIND "${header}" "${prefix}" pos)
        if(pos EQUAL 0)
          set(is_project TRUE)
        endif()
      endforeach()
      if(is_project AND NOT header MATCHES "^(${allowed_regex})")
        file(RELATIVE_PATH rel "${ROOT}" "${f}")
        list(APPEND violations "${rel}: includes \"${header}\" but ${folder}/ may include only ${allowed}")
      endif()
    endforeach()
  endforeach()
endforeach()
if(violations)
  list(JOIN violations "\n" text)
  message(FATAL_ERROR "Layering violations (DESIGN §2):\n${text}")
endif()
message(STATUS "layering: every include follows DESIGN §2")
