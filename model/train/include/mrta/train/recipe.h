// Recipes: a shipped policy as the stages that train it, end to end, resumably.
//
// A recipe file (assets/policies/recipes/*.recipe, docs/training.md#recipes) is a few
// sections of key=value lines:
//   [data NAME]   a dataset generated before the first stage (generator, tasks, count,
//                 seed, robots, range, capacity, speed, width, height), DIR/data/NAME.jsonl
//   [common]      training keys every stage starts from
//   [stage NAME]  one training run in DIR/NAME: the common keys, then its own
//   [override]    keys applied after every stage's own (what `--set` adds to a new run)
// In a value, @NAME is a dataset's file, or an earlier stage's policy-best.bin
// (`init=@clone`, `imitate_others=cam:@reinforce`, `selection=@sel200:10`).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mrta/sim/generators.h"
#include "mrta/train/config.h"
#include "mrta/train/library.h"
#include "mrta/train/metrics.h"

namespace mrta::train {

/// One [data NAME] section.
struct RecipeData {
  std::string name;
  sim::GeneratorSpec spec;
};

/// One [stage NAME] section: its key=value lines, references unresolved.
struct RecipeStage {
  std::string name;
  std::string keys;
};

/// A parsed recipe. Parse errors name the origin and line: "cam.recipe:12: ...".
struct Recipe {
  std::vector<RecipeData> data;
  std::string common;    ///< [common] lines
  std::vector<RecipeStage> stages;
  std::string overrides; ///< [override] lines
  std::string text;      ///< the source, as DIR/recipe.txt keeps it

  /// Throws std::invalid_argument("ORIGIN:LINE: problem").
  static Recipe Parse(const std::string& text, const std::string& origin);
  /// Stage i's configuration for a recipe run in `dir`: common, own and override keys,
  /// @references resolved. Throws std::invalid_argument naming the stage and the problem.
  TrainConfig StageConfig(size_t i, const std::string& dir) const;
  /// Where stage i runs, and a dataset's file, in a recipe run in `dir`.
  static std::string StageDir(const std::string& dir, const std::string& stage);
  static std::string DataFile(const std::string& dir, const std::string& data);
};

/// A metric line of a recipe run, with the stage that wrote it.
struct RecipeMetric {
  std::string stage;
  Metric metric;
};

/// Runs a recipe's stages in order in one directory: DIR/recipe.txt (the recipe),
/// DIR/data/ (its datasets), DIR/STAGE/ (each stage's run directory: config, checkpoint,
/// metrics, policies), and when every stage is done DIR/policy.bin (the last stage's
/// policy-best.bin) and DIR/recipe.json (per stage: directory, epochs, the epoch of its
/// policy-best.bin and that epoch's validation and selection figures).
class RecipeRun {
 public:
  /// A new recipe run in `dir` (created; must not hold one), its stages trained by
  /// `library` (kept by reference). `overrides` (key=value lines) are applied after
  /// every stage's keys and kept in DIR/recipe.txt.
  static std::unique_ptr<RecipeRun> Start(const std::string& recipeFile, const std::string& dir,
                                          const TrainingLibrary& library, const std::string& overrides = "");
  /// Continues the recipe run in `dir` at the stage and step its last checkpoint left.
  /// `overrides` go to the stage being resumed as Trainer::Resume's.
  static std::unique_ptr<RecipeRun> Resume(const std::string& dir, const TrainingLibrary& library,
                                           const std::string& overrides = "");
  /// True if `dir` holds a recipe run (DIR/recipe.txt).
  static bool IsRecipeRun(const std::string& dir);
  ~RecipeRun();

  /// Runs the stages until all are done or `*stop` becomes true (checked between steps;
  /// the stage saves a checkpoint). `onStage` sees each stage as it starts (its index
  /// and name); `onMetric` sees every metric line.
  void Run(const std::atomic<bool>* stop, const std::function<void(size_t, const std::string&)>& onStage,
           const std::function<void(const RecipeMetric&)>& onMetric);

  const Recipe& recipe() const;
  /// Stages completed so far.
  size_t StagesDone() const;

 private:
  RecipeRun();
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace mrta::train
