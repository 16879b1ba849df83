#pragma once
// vantage::mcap: an MCAP (https://mcap.dev/spec) writer and reader without middleware.

#include "vantage/mcap/reader.hpp"
#include "vantage/mcap/records.hpp"
#include "vantage/mcap/writer.hpp"
