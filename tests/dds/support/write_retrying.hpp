#pragma once
// A write tried again when Fast DDS refuses it. A round-trip test or benchmark that loses one
// sample fails: a range-image write in the echo failed once under CI load (DataWriter::write
// false; the cause was not identified, a KEEP_ALL history still full after max_blocking_time is
// the documented one).

#include "vantage/dds/participant.hpp"

namespace vantage::dds::testing {

/// Writer::write up to `attempts` times; the last failure if none took.
template <typename T>
Expected<void> write_retrying(Writer<T>& writer, const T& sample, int attempts = 5) {
  Expected<void> written = writer.write(sample);
  for (int i = 1; i < attempts && !written; ++i) written = writer.write(sample);
  return written;
}

}  // namespace vantage::dds::testing
