// glint: the command line. Parses flags, calls the library, maps errors to exit codes:
// 0 ok, 2 bad input or usage, 1 runtime failure.
#include <CLI/CLI.hpp>
#include <iostream>
#include <map>

#include "commands.h"
#include "glint/optics/error.h"
#include "glint/scenes/scene_parser.h"
#include "glint/studies/files.h"
#include "glint/studies/parallel.h"

namespace {

using namespace glint::app;

// The nearest of `candidates` to `word`, when it is close enough to be a typo.
std::string nearest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t bestD = word.size() / 3 + 2;
  for (const auto& c : candidates) {
    const std::size_t d = glint::scenes::editDistance(word, c);
    if (d < bestD) bestD = d, best = c;
  }
  return best;
}

std::vector<std::string> subcommandNames(const CLI::App& app) {
  std::vector<std::string> v;
  for (const auto* c : app.get_subcommands([](const CLI::App*) { return true; })) v.push_back(c->get_name());
  return v;
}

std::vector<std::string> optionNames(const CLI::App& app) {
  std::vector<std::string> v;
  for (const auto* o : app.get_options())
    for (const auto& l : o->get_lnames()) v.push_back("--" + l);
  return v;
}

// The deepest subcommand the parse selected (the app itself when none).
CLI::App* deepest(CLI::App* app) {
  for (auto* c : app->get_subcommands())
    if (c->parsed()) return deepest(c);
  return app;
}

// "did you mean" for what CLI11 did not expect: an option of the selected command, or one
// of its subcommands. Returns true when it printed a message.
bool suggest(CLI::App& app, const std::vector<std::string>& extras) {
  CLI::App* at = deepest(&app);
  for (const auto& x : extras) {
    const bool flag = x.rfind("-", 0) == 0;
    const std::string key = flag ? x.substr(0, x.find('=')) : x;
    const std::string near = nearest(key, flag ? optionNames(*at) : subcommandNames(*at));
    const std::string path = at == &app ? "glint" : "glint " + at->get_name();
    if (!flag && subcommandNames(*at).empty()) continue;  // a stray argument, not a mistyped command
    std::cerr << "error: " << path << ": unknown " << (flag ? "option " : "command ") << key;
    if (!near.empty()) std::cerr << " (did you mean " << near << "?)";
    std::cerr << "; see `" << path << " --help`\n";
    return true;
  }
  return false;
}

int helpFor(CLI::App& app, const std::vector<std::string>& path) {
  CLI::App* at = &app;
  std::string prefix;
  for (const auto& name : path) {
    CLI::App* next = nullptr;
    for (auto* c : at->get_subcommands([](const CLI::App*) { return true; }))
      if (c->get_name() == name) next = c;
    if (!next) {
      const std::string near = nearest(name, subcommandNames(*at));
      std::cerr << "error: glint help: unknown command " << name << (near.empty() ? "" : " (did you mean " + near + "?)") << "\n";
      return kExitInput;
    }
    prefix += (prefix.empty() ? "" : " ") + at->get_name();
    at = next;
  }
  std::cout << at->help(prefix);
  return kExitOk;
}

int run(int argc, char** argv) {
  CLI::App app{"glint: a physically based simulator of active infrared position sensors", "glint"};
  app.set_version_flag("--version", "glint " + glint::studies::glintVersion());
  app.require_subcommand(1);
  app.footer("\nExample:\n  glint simulate scenes/mouse4.toml --out out\n\n`glint help COMMAND` (or `glint COMMAND --help`) "
             "shows a command's flags; README.md lists the commands and docs/ explains them.");
  std::map<CLI::App*, Action> actions;
  for (auto add : {addCheck, addSimulate, addMesh, addLocalize, addCrlb, addPaper, addBench, addGap, addCalibrate, addLayout,
                   addRender, addPlot, addReport}) {
    const std::size_t before = app.get_subcommands({}).size();
    Action a = add(app);
    actions[app.get_subcommands({})[before]] = std::move(a);
  }
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return helpFor(app, {});
  if (args[0] == "help") return helpFor(app, {args.begin() + 1, args.end()});
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const bool unexpected = dynamic_cast<const CLI::ExtrasError*>(&e) || dynamic_cast<const CLI::RequiredError*>(&e);
    if (unexpected && suggest(app, app.remaining(true))) return kExitInput;
    const int code = app.exit(e);  // prints help/version (code 0) or the error
    return code == 0 ? kExitOk : kExitInput;
  }
  try {
    for (auto& [cmd, action] : actions)
      if (cmd->parsed()) return action();
    return kExitInput;
  } catch (const glint::InputError& e) {
    if (glint::studies::isRoot()) std::cerr << "error: " << e.what() << "\n";
    return kExitInput;
  } catch (const std::exception& e) {
    std::cerr << "glint: runtime failure: " << e.what() << "\n";
    return kExitRuntime;
  }
}

}  // namespace

int main(int argc, char** argv) {
  glint::studies::parallelInit(&argc, &argv);
  const int code = run(argc, argv);
  glint::studies::parallelFinalize();
  return code;
}
