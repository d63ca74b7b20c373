add_library(mcv_lang
  lexer.cpp
  parser.cpp
  expression.cpp
  interval.cpp
  value.cpp
  builtins_numpy.cpp
  checker.cpp
  evaluator.cpp)
mcverify_module(mcv_lang)
target_link_libraries(mcv_lang PUBLIC mcv_core)
