# LCM 1.3.1's lcm-gen decodes boolean arrays in Python as map(bool, ...), a one-shot iterator in
# Python 3 (no len(), no indexing, and encode() of the decoded message fails). Later LCM
# releases emit list(map(bool, ...)); do the same. Usage: cmake -DDIR=<python dir> -P this.
file(GLOB files ${DIR}/headcal/*.py)
foreach(f ${files})
  file(READ ${f} text)
  string(REGEX REPLACE "= map\\(bool, ([^\n]*)\\)\n" "= list(map(bool, \\1))\n" fixed "${text}")
  if(NOT fixed STREQUAL text)
    file(WRITE ${f} "${fixed}")
  endif()
endforeach()

# It also starts a byte array as "" (a str in Python 3), which encode() cannot write
# (bytearray of a str needs an encoding): a fresh message with a byte array, the link tag of
# move_request_t and move_status_t, would not encode. Start them as b"".
file(GLOB files ${DIR}/headcal/*.py)
foreach(f ${files})
  file(READ ${f} text)
  string(REGEX MATCHALL "bytearray\\(self\\.[A-Za-z0-9_]+\\[:" uses "${text}")
  set(fixed "${text}")
  foreach(u ${uses})
    string(REGEX REPLACE "bytearray\\(self\\.([A-Za-z0-9_]+)\\[:" "\\1" name "${u}")
    string(REPLACE "self.${name} = \"\"\n" "self.${name} = b\"\"\n" fixed "${fixed}")
  endforeach()
  if(NOT fixed STREQUAL text)
    file(WRITE ${f} "${fixed}")
  endif()
endforeach()
