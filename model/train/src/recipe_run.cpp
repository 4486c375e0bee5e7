// Running a recipe's stages in one directory, resumably (recipe.h).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mrta/io/scenario_io.h"
#include "mrta/sim/files.h"
#include "mrta/train/recipe.h"
#include "mrta/train/run_lock.h"

namespace mrta::train {

namespace fs = std::filesystem;

namespace {

/// A recipe's text (the file given, or DIR/recipe.txt), bounded as every key=value file.
std::string ReadRecipeText(const std::string& path) {
  return sim::ReadWholeFile(path, {sim::kMaxTextFileBytes, sim::Pipes::kRead, "recipe"});
}

/// Temporary files of writers killed mid-write, in the recipe run's own folders (each
/// stage's trainer cleans its directory).
void RemoveStale(const std::string& dir) {
  sim::RemoveStaleTempFiles(dir);
  sim::RemoveStaleTempFiles(dir + "/data");
}

}  // namespace

struct RecipeRun::Impl {
  const TrainingLibrary* library = nullptr;
  Recipe recipe;
  std::string dir;
  std::string resumeOverrides;  // for the stage resumed first and the stages after it
  std::unique_ptr<RunLock> lock;  // this process's claim on `dir`, for the run's life

  void WriteData() const {
    if (IsOtherRank()) return;  // data-parallel: rank 0's, read after the ranks meet
    fs::create_directories(dir + "/data");
    for (const RecipeData& d : recipe.data) {
      const std::string file = Recipe::DataFile(dir, d.name);
      if (fs::exists(file)) continue;  // generated before: the same seed gives the same file
      io::SaveScenarios(file, sim::Generate(d.spec));
    }
  }

  /// Stage i is done: its run directory's checkpoint has every epoch.
  bool Done(size_t i) const {
    const std::string sd = Recipe::StageDir(dir, recipe.stages[i].name);
    if (!fs::exists(sd + "/checkpoint.bin")) return false;
    return library->ResumeRun(sd, "")->Epoch() >= recipe.StageConfig(i, dir).epochs;
  }

  void WriteSummary() const;
};

RecipeRun::RecipeRun() : m_impl(std::make_unique<Impl>()) {}
RecipeRun::~RecipeRun() = default;

bool RecipeRun::IsRecipeRun(const std::string& dir) { return fs::exists(dir + "/recipe.txt"); }

std::unique_ptr<RecipeRun> RecipeRun::Start(const std::string& recipeFile, const std::string& dir,
                                            const TrainingLibrary& library, const std::string& overrides) {
  std::string text = ReadRecipeText(recipeFile);
  if (!overrides.empty()) text += "\n[override]\n" + overrides;
  Recipe recipe = Recipe::Parse(text, recipeFile);
  // Data-parallel: rank 0 alone writes the run; the other ranks read its files only
  // after they have met it (in the first stage's rendezvous).
  const bool writer = !IsOtherRank();
  if (writer && (IsRecipeRun(dir) || fs::exists(dir + "/checkpoint.bin"))) {
    throw std::invalid_argument(dir + " already holds a run (use --resume " + dir + ")");
  }
  if (writer) fs::create_directories(dir);
  std::unique_ptr<RecipeRun> run(new RecipeRun());
  if (writer) run->m_impl->lock = std::make_unique<RunLock>(dir);  // rank 0 holds it for every rank
  run->m_impl->library = &library;
  run->m_impl->recipe = std::move(recipe);
  run->m_impl->dir = dir;
  run->m_impl->WriteData();
  if (writer) sim::WriteFileAtomic(dir + "/recipe.txt", text);  // last: a recipe run exists once its data does
  return run;
}

std::unique_ptr<RecipeRun> RecipeRun::Resume(const std::string& dir, const TrainingLibrary& library,
                                             const std::string& overrides) {
  if (!IsRecipeRun(dir)) throw std::invalid_argument(dir + " holds no recipe run (no recipe.txt)");
  std::unique_ptr<RecipeRun> run(new RecipeRun());
  if (!IsOtherRank()) {  // rank 0 holds it for every rank, and alone cleans up
    run->m_impl->lock = std::make_unique<RunLock>(dir);
    RemoveStale(dir);
  }
  run->m_impl->library = &library;
  run->m_impl->recipe = Recipe::Parse(ReadRecipeText(dir + "/recipe.txt"), dir + "/recipe.txt");
  run->m_impl->dir = dir;
  run->m_impl->resumeOverrides = overrides;
  run->m_impl->WriteData();
  return run;
}

const Recipe& RecipeRun::recipe() const { return m_impl->recipe; }

size_t RecipeRun::StagesDone() const {
  size_t n = 0;
  while (n < m_impl->recipe.stages.size() && m_impl->Done(n)) ++n;
  return n;
}

void RecipeRun::Run(const std::atomic<bool>* stop, const std::function<void(size_t, const std::string&)>& onStage,
                    const std::function<void(const RecipeMetric&)>& onMetric) {
  Impl& m = *m_impl;
  const Recipe& r = m.recipe;
  for (size_t i = 0; i < r.stages.size(); ++i) {
    const std::string& name = r.stages[i].name;
    const std::string sd = Recipe::StageDir(m.dir, name);
    TrainConfig config = r.StageConfig(i, m.dir);
    std::unique_ptr<TrainingRun> trainer;
    if (fs::exists(sd + "/checkpoint.bin")) {
      trainer = m.library->ResumeRun(sd, m.resumeOverrides);
    } else {
      // A stage's init= and teachers are earlier stages' policy-best.bin: say which is missing.
      for (size_t s = 0; s < i; ++s) {
        const std::string ref = Recipe::StageDir(m.dir, r.stages[s].name) + "/policy-best.bin";
        const std::string text = config.ToText();
        if (text.find(ref) != std::string::npos && !fs::exists(ref)) {
          throw std::invalid_argument("recipe stage '" + name + "' needs " + ref + ", which stage '" + r.stages[s].name +
                                      "' did not write: no epoch qualified (selection_reference)");
        }
      }
      if (!m.resumeOverrides.empty()) {
        const std::string problem = config.Apply(m.resumeOverrides);
        if (!problem.empty()) throw std::invalid_argument("--set: " + problem);
      }
      trainer = m.library->NewRun(config, sd);
    }
    if (trainer->Epoch() >= trainer->config().epochs) continue;
    if (onStage) onStage(i, name);
    trainer->Run(stop, [&](const Metric& metric) {
      if (onMetric) onMetric(RecipeMetric{name, metric});
    });
    if (trainer->Epoch() < trainer->config().epochs) return;  // stopped: the stage saved its checkpoint
  }
  m.WriteSummary();
  RemoveStale(m.dir);
}

void RecipeRun::Impl::WriteSummary() const {
  if (IsOtherRank()) return;
  // Per stage, the epoch that wrote its policy-best.bin last and that epoch's figures.
  nlohmann::json stages = nlohmann::json::array();
  for (const RecipeStage& stage : recipe.stages) {
    const std::string sd = Recipe::StageDir(dir, stage.name);
    nlohmann::json s = {{"stage", stage.name}, {"dir", sd}};
    int epochs = 0;
    for (const Metric& m : ReadMetricsFile(sd + "/metrics.jsonl")) {
      if (!m.IsEpoch()) continue;
      ++epochs;
      if (!m.epoch.policyBest) continue;
      s["best_epoch"] = m.epoch.epoch;
      s["best_validation_cost"] = m.epoch.validationCost;
      s["best_validation_completion"] = m.epoch.validationCompletion;
      if (!m.epoch.selection.empty()) s["best_selection_cost"] = m.epoch.selectionCost;
      if (m.epoch.selectionWin) s["best_selection_min_win"] = m.epoch.selectionMinWin;
    }
    s["epochs"] = epochs;
    stages.push_back(s);
  }
  const std::string last = Recipe::StageDir(dir, recipe.stages.back().name) + "/policy-best.bin";
  nlohmann::json summary = {{"stages", stages}};
  if (fs::exists(last)) {
    sim::WriteFileAtomic(dir + "/policy.bin", sim::ReadWholeFile(last, {sim::kMaxWeightFileBytes, sim::Pipes::kRefuse, "weight file"}));
    summary["policy"] = dir + "/policy.bin";
  } else {
    summary["policy"] = nullptr;  // the last stage wrote no policy-best.bin
  }
  // Paths need not be UTF-8: U+FFFD for each bad byte.
  sim::WriteFileAtomic(dir + "/recipe.json", summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

}  // namespace mrta::train
