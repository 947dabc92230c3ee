// Command-line errors through the real binary: every CLI11 parse or validation error exits 2 with a message
// that names the option, the value and what was expected, and writes nothing.
#include "app/cli_helpers.hpp"

#include <vector>

using namespace iaplan::test;

namespace {

const std::string kConfig = std::string(IAPLAN_CONFIG_DIR) + "/default.yaml";

struct Case {
  std::string args;
  std::vector<std::string> messages;  ///< each expected in the output
};

/// Runs every case against a scratch directory holding one pre-existing output file, `existing.json`, that
/// the commands are pointed at where they take an output file: it must keep its bytes.
void expect_exit_2(const std::vector<Case>& cases) {
  ScratchDir dir;
  const std::string existing = dir / "existing.json";
  write_text(existing, "{\"keep\": true}\n");
  for (const Case& c : cases) {
    std::string args = c.args;
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"DIR", dir.path().string()},
                                   {"CONFIG", kConfig},
                                   {"EXISTING", existing}}) {
      for (auto pos = args.find(from); pos != std::string::npos; pos = args.find(from, pos + to.size())) {
        args.replace(pos, from.size(), to);
      }
    }
    const CommandResult r = run_iaplan(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
    for (const auto& m : c.messages) {
      EXPECT_NE(r.output.find(m), std::string::npos) << args << "\n" << r.output;
    }
    EXPECT_EQ(r.output.find("1.79769"), std::string::npos) << r.output;  // CLI11's unbounded range
    EXPECT_EQ(slurp(existing), "{\"keep\": true}\n") << args;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out")) << "a failed command created its output directory";
}

}  // namespace

TEST(CliErrors, NegativeAndMalformedCountsNameOptionAndValue) {
  expect_exit_2({
      {"generate --config CONFIG --episodes -5 --out DIR/out",
       {"iaplan: error: --episodes: -5 is not a positive integer", "Run 'iaplan generate --help' for the options."}},
      {"generate --config CONFIG --episodes 2.5 --out DIR/out", {"--episodes: 2.5 is not a positive integer"}},
      {"generate --config CONFIG --episodes 4 --jobs 0 --out DIR/out",
       {"--jobs: 0 is not a number of worker processes in [1, 256]"}},
      {"simulate --config CONFIG --seed -5 --out DIR/out",
       {"--seed: -5 is not an integer in [0, 18446744073709551615]"}},
      {"synthetic-dataset --out DIR/out --duration 5", {"--duration: 5 is not an episode length in [9, 600] s"}},
      {"train --data DIR --out EXISTING --epochs -1", {"--epochs: -1 is not an epoch count in [1, 100000]"}},
      {"evaluate --data DIR --json EXISTING --threads 0", {"--threads: 0 is not a thread count in [1, 256]"}},
      {"dataset --logs DIR --out DIR/out --stride-s nan", {"--stride-s: nan is not a time in [0.1, 60] s"}},
      {"import-ngsim --in EXISTING --out DIR/out --speed-limit -3",
       {"--speed-limit: -3 is not a speed limit in [0.1, 100] m/s"}},
      {"import-ngsim --in EXISTING --out DIR/out --split 0.7,0.2",
       {"--split: '0.7,0.2': expected three fractions TRAIN,VALIDATION,TEST that sum to 1"}},
      {"import-ngsim --in EXISTING --out DIR/out --split 0.7,x,0.2", {"--split: '0.7,x,0.2': 'x' is not a fraction"}},
      {"import-ngsim --in EXISTING --out DIR/out --neighbour-range -5",
       {"--neighbour-range: -5 is not a distance >= 0 m (0: no neighbour rows)"}},
      {"import-ngsim --in EXISTING --out DIR/out --split-seed -1",
       {"--split-seed: -1 is not an integer in [0, 18446744073709551615]"}},
      {"compare-predictors --student-data DIR --test DIR --teacher-data DIR --out DIR/out --seeds 0",
       {"--seeds: 0 is not a seed count in [1, 1000]"}},
      {"compare-predictors --student-data DIR --test DIR --teacher-data DIR --out DIR/out --jobs 0",
       {"--jobs: 0 is not a number of worker processes in [1, 256]"}},
      {"compare-predictors --student-data DIR --test DIR --teacher-data DIR --out DIR/out --epochs 2.5",
       {"--epochs: 2.5 is not an epoch count in [1, 100000]"}},
  });
}

TEST(CliErrors, MissingFilesAndUnknownValuesAreNamed) {
  expect_exit_2({
      {"generate --config DIR/x.yaml --episodes 5 --out DIR/out", {"--config: file '", "/x.yaml' does not exist"}},
      {"simulate --config DIR --out DIR/out", {"--config: '", "' is a directory, expected a file"}},
      {"train --data DIR/nodata --out DIR/m.pt", {"--data: directory '", "/nodata' does not exist"}},
      {"train --data DIR --out DIR", {"--out: '", "' is a directory, expected a file name"}},
      {"train --data DIR --out DIR/m.pt --stage pupil",
       {"--stage: 'pupil' is not one of teacher, hint, distill, student, hai, ctf, finetune"}},
      {"import-ngsim --in EXISTING --out DIR/out --mode every", {"--mode: 'every' is not one of lane-change, all"}},
      {"compare-predictors --student-data DIR/nodata --test DIR --teacher EXISTING --out DIR/out",
       {"--student-data: directory '", "/nodata' does not exist"}},
      {"compare-predictors --student-data DIR --test DIR --teacher DIR/none.pt --out DIR/out",
       {"--teacher: file '", "/none.pt' does not exist"}},
      {"evaluate --model teacher --data DIR --json DIR/e.json", {"--model: 'teacher' is not NAME=FILE"}},
      {"evaluate --model t=DIR/none.pt --data DIR --json DIR/e.json", {"--model: file '", "none.pt' does not exist"}},
      {"dataset --logs EXISTING --out DIR/out", {"--logs: '", "existing.json' is a file, expected a directory"}},
      {"dataset --logs DIR --out EXISTING", {"--out: '", "existing.json' is a file, expected a directory"}},
      {"generate --config CONFIG --episodes 2 --out EXISTING/o",
       {"--out: '", "existing.json/o' cannot be created: '", "existing.json' is not a directory"}},
      {"experiment --config CONFIG --episodes 2 --out EXISTING/o",
       {"--out: '", "existing.json/o' cannot be created: '", "existing.json' is not a directory"}},
  });
}

TEST(CliErrors, UnknownCommandsOptionsAndRepeatsExitTwo) {
  expect_exit_2({
      {"frobnicate",
       {"iaplan: error: unknown command 'frobnicate' (commands: calibrate, compare-predictors, counterfactual, "
        "coverage, dataset, evaluate, experiment, generate,"}},
      {"", {"iaplan: error: no command given (commands: calibrate, compare-predictors, counterfactual, coverage,"}},
      // A misspelt option is reported, not the required option it was meant to be.
      {"generate --confg CONFIG --episodes 2 --out DIR/out",
       {"unknown option or unexpected argument: --confg ", "Run 'iaplan generate --help' for the options."}},
      {"generate --config CONFIG --episodes 3 --episodes 4 --out DIR/out", {"--episodes: given more than once"}},
      {"generate --config CONFIG --out DIR/out --episodes", {"--episodes: expects a value"}},
      {"generate --config CONFIG --out DIR/out", {"--episodes is required"}},
  });
}

TEST(CliErrors, HelpAndVersionExitZero) {
  for (const std::string args : {"--help", "--version", "generate --help"}) {
    const CommandResult r = run_iaplan(args);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.output;
    EXPECT_EQ(r.output.find("error:"), std::string::npos) << args << "\n" << r.output;
    if (args == "generate --help") {
      EXPECT_NE(r.output.find("--episodes INT:POSITIVE REQUIRED"), std::string::npos) << r.output;
    }
  }
}
