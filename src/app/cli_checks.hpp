#pragma once
// Validators for command-line values whose messages a person can read. CLI11 prefixes a validator's message
// with the option's name, so `--episodes -5` fails with "--episodes: -5 is not a positive integer" (CLI11's
// own numeric ranges print their bounds as 1.79769e+308). main() turns every such error into exit code 2.

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace iaplan::app::checks {

/// A decimal integer in [min, max], e.g. what = "a positive integer" or "an integer in [1, 256]".
CLI::Validator integer_in(long long min, long long max, const std::string& what);
/// A decimal integer >= 1 that fits an int.
CLI::Validator positive_integer();
/// A decimal integer in [0, 2^64 − 1] (seeds).
CLI::Validator unsigned_integer();
/// A finite number in [min, max]; `what` names it with its unit, e.g. "a time in [0.1, 60] s".
CLI::Validator number_in(double min, double max, const std::string& what);
/// A finite number > 0; `what` names it with its unit, e.g. "a positive speed in m/s".
CLI::Validator positive_number(const std::string& what);
/// One of `allowed` (exact match).
CLI::Validator one_of(const std::vector<std::string>& allowed);
/// A path to an existing regular file.
CLI::Validator existing_file();
/// A path to an existing directory.
CLI::Validator existing_directory();
/// A path where a file can be written: not an existing directory.
CLI::Validator output_file();
/// A path where a directory can be written: not an existing regular file.
CLI::Validator output_directory();

/// NAME=FILE with an existing FILE (--model of evaluate and counterfactual; the name rules are
/// predict::parse_model_spec's, checked when the specs are parsed).
CLI::Validator model_spec();

}  // namespace iaplan::app::checks
