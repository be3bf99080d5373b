# cmake -DTEXT=FILE -DDOC=FILE -P docs_hold_text.cmake: fails unless DOC holds
# TEXT word for word (the prose a generator writes into a page and the page as
# committed: bench_accuracy's bench/accuracy_request_text.md in docs/accuracy.md).
file(READ "${TEXT}" text)
file(READ "${DOC}" doc)
string(FIND "${doc}" "${text}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "${DOC} does not hold ${TEXT} word for word: edit the text, then "
                      "regenerate the page (or copy the text into it where the page says the same)")
endif()
message(STATUS "${DOC} holds ${TEXT} at character ${at}")
