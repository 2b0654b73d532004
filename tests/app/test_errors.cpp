// The catalogue of input errors (docs/errors.md): every error glint detects, run
// through the command line, with its exit code and message. A test checks that the
// catalogue in the docs and this table list the same ids.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace {

struct Case {
  const char* id;
  std::vector<std::string> args;  // {S}: scenes/, {D}: the fixture folder
  int code;
  const char* message;            // a substring of stderr
};

const fs::path& dir() {
  static const fs::path d = [] {
    const fs::path p = fs::temp_directory_path() / ("glint_errors_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    auto put = [&](const char* name, const std::string& text) { std::ofstream(p / name, std::ios::binary) << text; };
    const std::string H = "position,x,y,z,emitter,receiver,power,stderr\n";
    put("syntax.toml", "x = [\n");
    put("two.toml", "units = \"cm\"\n[[sensors]]\nname = \"A\"\nposition = [0.0, 0.0, 0.0]\n[[sensors]]\nname = \"B\"\n"
                    "position = [1.0, 0.0, 0.0]\n[object]\nshape = \"sphere\"\nradius = 0.5\nposition = [0.0, 0.0, 1.0]\n");
    put("nosensors.toml", "units = \"cm\"\n[object]\nradius = 0.5\n");
    put("empty.obj", "v 0 0 0\nv 1 0 0\n");
    put("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    put("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    put("garbage.obj", std::string("\x01\x02\xff\xfe garbage \x00\x13", 16));
    put("badheader.csv", "pos,x\n");
    put("twice.csv", "position,emitter,receiver,power,power\n");
    put("pattern-order.csv", "angle_deg,value\n0,1\n20,0.5\n10,0.7\n");
    put("pattern-row.csv", "angle_deg,value\n0,1\n10;0.5\n");
    put("named.toml", "units = \"cm\"\n[[sensors]]\nname = \"A\"\nposition = [0.0, 0.0, 0.0]\n[[sensors]]\nname = \"B\"\n"
                      "position = [6.0, 1.0, 0.0]\n[[sensors]]\nname = \"C\"\nposition = [3.0, 7.0, 0.0]\n[object]\nshape = \"sphere\"\n"
                      "radius = 0.5\nposition = [3.0, 3.0, 3.0]\nmaterial = \"nail\"\n[materials.nail]\nmodel = \"phong\"\nexponent = 20.0\n");
    put("brdf-row.csv", "theta_in,theta_out,phi_diff,brdf\n0,0,0,0.2\n0,0,180,abc\n");
    put("short.binary", std::string("\x5a\x00\x00\x00\x5a\x00\x00\x00\xb4\x00\x00\x00", 12) + std::string(64, '\0'));
    put("xonly.csv", "position,x,emitter,receiver,power\n");
    put("empty.csv", "");
    put("unknown.csv", H + "0,0.05,0.04,0.03,F1,G7,1.0,0\n");
    put("part.csv", "position,emitter,receiver,power\n0,PD,PD,1.0\n");
    put("nonnum.csv", H + "0,0.05,0.04,0.03,F1,F1,abc,0\n");
    put("short.csv", H + "0,0.05,0.04,0.03,F1,F1\n");
    put("dup.csv", H + "0,0.05,0.04,0.03,F1,F1,1.0,0\n0,0.05,0.04,0.03,F1,F1,1.0,0\n");
    put("truth.csv", H + "0,0.05,0.04,0.03,F1,F1,1.0,0\n0,0.06,0.04,0.03,F1,F2,1.0,0\n");
    put("nanneg.csv", H + "0,0.05,0.04,0.03,F1,F1,nan,0\n0,0.05,0.04,0.03,F1,F2,-1,0\n0,0.05,0.04,0.03,F1,F3,0,0\n");
    put("huge.obj", "v 0 0 0\nv 1e12 0 0\nv 0 1e12 0\nf 1 2 3\n");
    // A binary glTF header that claims 2 GB in a file of 20 bytes.
    put("bad.glb", std::string("glTF\x02\x00\x00\x00\x00\x00\x00\x80\x00\x00\x00\x00JSON", 20));
    ::mkfifo((p / "pipe.obj").c_str(), 0644);
    put("bigindex.csv", H + "100000000000000000000000,0.05,0.04,0.03,F1,F1,1.0,0\n");
    put("notjson.json", "x");
    put("othermodel.json", "{\"format\": \"something else\"}");
    return p;
  }();
  return d;
}

const std::vector<Case>& cases() {
  static const std::vector<Case> c = {
      // Scene file.
      {"E-SCENE-MISSING", {"check", "{D}/no_such.toml"}, 2, "no_such.toml: cannot open scene file"},
      {"E-SCENE-FOLDER", {"check", "{D}"}, 2, ": is a folder, not a scene file"},
      {"E-SCENE-SYNTAX", {"check", "{D}/syntax.toml"}, 2, "syntax.toml:1:7: syntax error"},
      {"E-SCENE-UNKNOWN-KEY", {"check", "{S}/mouse4.toml", "--set", "object.radiuss=1.0"}, 2, "unknown key object.radiuss (did you mean object.radius?)"},
      {"E-SCENE-TYPE", {"check", "{S}/mouse4.toml", "--set", "object.radius=\"big\""}, 2, "object.radius must be a number (got string)"},
      {"E-SCENE-RANGE", {"check", "{S}/mouse4.toml", "--set", "object.radius=-1"}, 2, "object.radius must be > 0 (got -1)"},
      {"E-SCENE-MAGNITUDE", {"check", "{S}/mouse4.toml", "--set", "object.radius=1e300"}, 2, "object.radius is out of range"},
      {"E-SCENE-REQUIRED", {"check", "{D}/nosensors.toml"}, 2, "sensors is required"},
      {"E-SCENE-MAGNITUDE-AREA", {"check", "{S}/mouse4.toml", "--set", "receiver.area=1e-320"}, 2, "receiver.area is out of range"},
      {"E-SCENE-MAGNITUDE-INTENSITY", {"check", "{S}/mouse4.toml", "--set", "emitter.intensity=1e308"}, 2, "emitter.intensity is out of range"},
      {"E-SCENE-MAGNITUDE-GAIN", {"check", "{S}/mouse4.toml", "--set", "simulation.gain=1e308"}, 2, "simulation.gain is out of range"},
      {"E-SCENE-MAGNITUDE-NOISE", {"check", "{S}/mouse4-lambert.toml", "--set", "noise.integration_time_s=1e300"}, 2, "noise.integration_time_s is out of range"},
      {"E-SCENE-PATTERN", {"check", "{S}/hand-left.toml", "--set", "emitter.pattern=[[5.0,1.0],[10.0,0.5]]"}, 2, "the first angle must be 0 deg"},
      {"E-SCENE-PATTERN-FILE", {"check", "{S}/hand-left.toml", "--set", "receiver.pattern=\"{D}/pattern-order.csv\""}, 2, "pattern-order.csv: row 3 (10 deg, 0.7): angles must increase strictly"},
      {"E-SCENE-PATTERN-ROW", {"check", "{S}/hand-left.toml", "--set", "receiver.pattern=\"{D}/pattern-row.csv\""}, 2, "pattern-row.csv:3: expected angle_deg,value"},
      {"E-SCENE-PATTERN-PLANES", {"check", "{S}/hand-left.toml", "--set", "receiver.pattern_90=[[0.0,1.0],[90.0,0.0]]"}, 2, "receiver.pattern_90 needs receiver.pattern (the plane phi = 0) in the same table"},
      {"E-SCENE-PATTERN-SPEC", {"check", "{S}/mouse4.toml", "--set", "emitter.pattern=[[0.0,1.0],[90.0,0.0]]"}, 2, "emitter.pattern cannot be given together with emitter.exponent"},
      {"E-SCENE-READOUT", {"check", "{S}/mouse4.toml", "--set", "readout.watts_per_count=0"}, 2, "readout.watts_per_count must be > 0"},
      {"E-SCENE-READOUT-SATURATION", {"check", "{S}/mouse4.toml", "--set", "readout.watts_per_count=1e-9", "--set", "readout.offset_counts=100", "--set", "readout.saturation_counts=50"}, 2, "readout.saturation_counts must be above offset_counts"},
      {"E-SCENE-MAGNITUDE-RADIUS", {"check", "{S}/mouse4.toml", "--set", "emitter.radius=1e308"}, 2, "emitter.radius is out of range"},
      {"E-SCENE-NAME", {"check", "{S}/mouse4.toml", "--set", "sensors[0].name=\"F\\u0000\""}, 2, "sensors[0].name must not contain commas, quotes, line breaks or control characters"},
      {"E-SCENE-SET-KEY", {"check", "{S}/mouse4.toml", "--set", "a.b=1"}, 2, "--set a.b=1: unknown key a"},
      {"E-SCENE-SET-NUMBER", {"check", "{S}/mouse4.toml", "--set", "object.radius=1e999"}, 2, "--set object.radius=1e999: 1e999 is not a finite number"},
      {"E-SCENE-SET-INDEX", {"check", "{S}/mouse4.toml", "--set", "sensors[-1].name=\"X\""}, 2, "bad index in \"sensors[-1]\" (an index is a whole number >= 0)"},
      {"E-MESH-RANGE", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}/huge.obj\""}, 2, "is out of range (a vertex"},
      {"E-MESH-FOLDER", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}\""}, 2, "is a folder, not a mesh file"},
      {"E-MESH-NOT-A-FILE", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}/pipe.obj\""}, 2, "is not a regular file"},
      {"E-MESH-GLB-SIZE", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}/bad.glb\""}, 2, "declares 2147483648 bytes but has 20"},
      {"E-SCENE-UNITS", {"check", "{S}/mouse4.toml", "--set", "units=\"inch\""}, 2, "units must be \"m\", \"cm\" or \"mm\" (got \"inch\")"},
      {"E-SCENE-FEW-SENSORS", {"check", "{D}/two.toml"}, 2, "sensors: at least three sensors are needed (got 2)"},
      {"E-SCENE-PAIRS", {"check", "{S}/tri-1pd.toml", "--set", "pairs=[[\"PD\",\"L1\"]]"}, 2, "pairs[0] \"PD\" is a receiver, not an emitter"},
      {"E-SCENE-FEW-PAIRS", {"check", "{S}/tri-1pd.toml", "--set", "pairs=[[\"L1\",\"PD\"]]"}, 2, "pairs: at least three measured (emitter, receiver) pairs are needed (got 1)"},
      {"E-SCENE-DUPLICATE-NAME", {"check", "{S}/mouse4.toml", "--set", "sensors[1].name=\"F1\""}, 2, "sensors[1].name duplicates the name of sensors[0]"},
      {"E-SCENE-ZERO-NORMAL", {"check", "{S}/mouse4.toml", "--set", "sensors[0].normal=[0.0,0.0,0.0]"}, 2, "sensors[0].normal must not be the zero vector"},
      {"E-SCENE-EXCLUSIVE", {"check", "{S}/mouse4.toml", "--set", "emitter.half_angle_deg=30.0"}, 2, "emitter.half_angle_deg cannot be given together with emitter.exponent"},
      {"E-SCENE-EMPTY-GRID", {"check", "{S}/mouse4.toml", "--set", "positions.grid={ min = [0.0, 0.0, 1.0], max = [1.0, 1.0, 1.0], steps = [0, 1, 1] }"}, 2, "positions.grid.steps[0] must be >= 1: the grid is empty"},
      {"E-SCENE-ON-SENSOR", {"check", "{S}/mouse4.toml", "--set", "positions.list=[[3.0,2.0,0.0]]"}, 2, "coincides with a sensor (F1)"},
      {"E-SCENE-OVERLAP", {"check", "{S}/mouse4.toml", "--set", "positions.list=[[5.0,4.0,3.0],[5.0,4.0,0.3]]"}, 2,
       "object: cuts the sensor plane at sweep position 1 (5, 4, 0.3) cm, reaching 0.2 cm below it"},
      {"E-OBJECTS-OVERLAP", {"check", "{S}/ball-and-bezel.toml", "--set", "objects[0].position=[11.0,4.0,0.6]"}, 2,
       "objects[0]: the tracked object cuts the fixed objects[1] at sweep position 0 (11, 4, 0.6) cm"},
      {"E-FIXED-CUTS-PLANE", {"check", "{S}/ball-and-bezel.toml", "--set", "objects[1].position=[0.0,0.0,-1.0]"}, 2,
       "objects[1]: the fixed object cuts the sensor plane, reaching 1 cm below it"},
      {"E-OBJECTS-CONFLICT", {"check", "{S}/mouse4.toml", "--set", "objects=[{shape=\"sphere\",radius=1.0}]"}, 2,
       "objects cannot be given together with [object]"},
      {"E-OBJECTS-TRACKED", {"check", "{S}/ball-and-bezel.toml", "--set", "objects[0].tracked=true", "--set", "objects[1].tracked=true"}, 2,
       "objects[1].tracked = true, but objects[0] is tracked already"},
      {"E-OBJECTS-POSITION", {"check", "{S}/ball-and-bezel.toml", "--set",
        "objects=[{shape=\"sphere\",radius=0.5,position=[5.0,4.0,3.0]},{shape=\"sphere\",radius=0.5}]"}, 2,
       "objects[1].position is required (a fixed object stands at its position"},
      {"E-MATERIAL-CONFLICT", {"check", "{S}/mouse4-lambert.toml", "--set", "object.material=\"skin\"", "--set", "material={}"}, 2,
       "[material] cannot be given together with object.material"},
      {"E-MATERIAL-UNDEFINED", {"check", "{D}/named.toml", "--set", "object.material=\"skin\""}, 2, "object.material names no [materials.skin] table (defined: nail)"},
      {"E-MATERIAL-PART", {"check", "{S}/hand-left.toml", "--set", "object.material_map={ skin = \"gloss\" }", "--set",
        "materials.gloss.model=\"phong\"", "--set", "materials.gloss.exponent=20.0"}, 2,
       "the mesh part \"Default_Material\" of"},
      {"E-MATERIAL-MIXTURE", {"check", "{S}/mouse4.toml", "--set", "material.model=\"mixture\"", "--set",
        "material.components=[{model=\"lambert\",reflectance=0.8,weight=1.0},{model=\"lambert\",reflectance=0.5,weight=0.5}]"}, 2,
       "material.components reflect more light than they receive: the sum of weight x reflectance is 1.05"},
      {"E-MATERIAL-TABLE", {"check", "{S}/mouse4-measured.toml", "--set", "material.file=\"{D}/brdf-row.csv\""}, 2, "brdf-row.csv:3: field 4 is not a number"},
      {"E-MATERIAL-MERL", {"check", "{S}/mouse4-measured.toml", "--set", "material.file=\"{D}/short.binary\""}, 2,
       "short.binary: not a MERL .binary BRDF: 76 bytes (expected 34992012"},
      {"E-SCENE-SET-SYNTAX", {"check", "{S}/mouse4.toml", "--set", "object.radius"}, 2, "--set object.radius: expected KEY=VALUE"},
      {"E-SCENE-SET-VALUE", {"check", "{S}/mouse4.toml", "--set", "object.shape=a\\d"}, 2, "the value is not a TOML value"},
      {"E-MESH-MISSING", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}/nope.obj\""}, 2, "object.mesh cannot open mesh file"},
      {"E-MESH-UNREADABLE", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}/garbage.obj\""}, 2, "object.mesh: mesh"},
      {"E-MESH-EMPTY", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}/empty.obj\""}, 2, "object.mesh: cannot process mesh"},
      {"E-MESH-NAN", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}/nan.obj\""}, 2, "has a non-finite vertex"},
      {"E-MESH-DEGENERATE", {"check", "{S}/mouse4.toml", "--set", "object.shape=\"mesh\"", "--set", "object.mesh=\"{D}/flat.obj\""}, 2, "has no (non-degenerate) triangles"},
      // Measurement file.
      {"E-MEAS-MISSING", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/none.csv"}, 2, "none.csv: cannot open measurement file"},
      {"E-MEAS-FOLDER", {"localize", "{S}/mouse4.toml", "--measurements", "{D}"}, 2, ": is a folder, not a measurement file"},
      {"E-MEAS-EMPTY", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/empty.csv"}, 2, "empty.csv:1: empty file (expected the header)"},
      {"E-MEAS-HEADER", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/badheader.csv"}, 2, "badheader.csv:1: wrong header: no column \"position\""},
      {"E-MEAS-COLUMN-TWICE", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/twice.csv"}, 2, "twice.csv:1: the header names column \"power\" twice"},
      {"E-MEAS-TRUTH-COLUMNS", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/xonly.csv"}, 2, "xonly.csv:1: the truth needs all three columns x, y, z"},
      {"E-MEAS-UNKNOWN-SENSOR", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/unknown.csv"}, 2, "unknown.csv:2: receiver \"G7\" is not a sensor of the scene"},
      {"E-MEAS-WRONG-PART", {"localize", "{S}/tri-1pd.toml", "--measurements", "{D}/part.csv"}, 2, "part.csv:2: emitter \"PD\" is a receiver of the scene, not an emitter"},
      {"E-MEAS-NOT-A-NUMBER", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nonnum.csv"}, 2, "nonnum.csv:2: power \"abc\" is not a number"},
      {"E-MEAS-SHORT-ROW", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/short.csv"}, 2, "short.csv:2: short row (6 fields, the header has 8)"},
      {"E-MEAS-DUPLICATE", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/dup.csv"}, 2, "dup.csv:3: duplicate row for position 0, F1 -> F1"},
      {"E-MEAS-TRUTH", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/truth.csv"}, 2, "truth.csv:3: x, y, z differ from earlier rows of position 0"},
      {"E-MEAS-POSITION-RANGE", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/bigindex.csv"}, 2, "bigindex.csv:2: position 100000000000000000000000 is out of range"},
      {"W-MEAS-BAD-POWER", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--out", "{D}/est.csv"}, 0, "nanneg.csv:3: left out: power = -1"},
      // Calibrated model.
      {"E-MODEL-NOT-JSON", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--model", "{D}/notjson.json"}, 2, "notjson.json: not a JSON file"},
      {"E-MODEL-FORMAT", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--model", "{D}/othermodel.json"}, 2, "othermodel.json: format: not a glint calibrated model"},
      {"E-MODEL-FOLDER", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--model", "{D}"}, 2, ": is a folder, not a calibrated model file"},
      // Command line.
      {"E-CLI-UNKNOWN-COMMAND", {"simulat", "{S}/mouse4.toml"}, 2, "glint: unknown command simulat (did you mean simulate?)"},
      {"E-CLI-UNKNOWN-OPTION", {"simulate", "{S}/mouse4.toml", "--thread", "2"}, 2, "glint simulate: unknown option --thread (did you mean --threads?)"},
      {"E-CLI-MISSING-ARGUMENT", {"simulate"}, 2, "SCENE is required"},
      {"E-CLI-RANGE", {"simulate", "{S}/mouse4.toml", "--threads", "-1"}, 2, "--threads: must be 0 (every hardware thread) or a thread count"},
      {"E-CLI-THREADS", {"simulate", "{S}/mouse4.toml", "--threads", "1073741824"}, 2, "--threads: must be 0 (every hardware thread) or a thread count up to 4096 (got 1073741824)"},
      {"E-CLI-NOT-FINITE", {"simulate", "{S}/mouse4.toml", "--target-rel-error", "nan"}, 2, "--target-rel-error: must be a finite number (got nan)"},
      {"E-CLI-BELOW", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--bound", "-1"}, 2, "--bound: must be > 0 (got -1)"},
      {"E-RESOURCE-MEMORY", {"gap", "{S}/mouse4.toml", "--set", "gap.grid={ min = [1.0, 1.0, 1.0], max = [2.0, 2.0, 2.0], steps = [1000, 1000, 1000] }", "--out", "{D}/gapmem"}, 2, "of memory, more than the limit"},
      {"E-RESOURCE-DISK", {"simulate", "{S}/mouse4.toml", "--set", "positions.grid={ min = [1.0, 1.0, 1.0], max = [2.0, 2.0, 2.0], steps = [2000, 2000, 2000] }", "--out", "{D}/simdisk"}, 2, "free: free some space or write elsewhere"},
      {"E-RUN-READ-ONLY", {"crlb", "{S}/mouse4.toml", "--out", "/proc/crlb.csv"}, 1, "/proc/crlb.csv: cannot write"},
      {"E-OUT-FOLDER", {"crlb", "{S}/mouse4.toml", "--out", "{D}"}, 2, ": is a folder, not a file (name the file to write)"},
      {"E-OUT-FILE", {"simulate", "{S}/mouse4.toml", "--out", "{D}/empty.csv/run"}, 2, "empty.csv is a file, not a folder"},
      {"E-CLI-METHOD", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--method", "magic"}, 2, "--method: unknown method \"magic\""},
      {"E-CLI-MODEL", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--model", "cubic"}, 2, "--model cubic: expected sum, product or a calibrated model file"},
      {"E-CLI-NOISE", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--noise", "loud"}, 2, "--noise loud: expected rel=NUMBER, abs=NUMBER or scene"},
      {"E-CLI-NOISE-SCENE", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--noise", "scene"}, 2, "mouse4.toml has no [noise] table to weigh the readings by"},
      {"E-CLI-GAIN", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--gain", "-3"}, 2, "--gain -3: expected unknown, known or a positive number"},
      {"E-LAYOUT-OBJECTIVE", {"layout", "optimize", "{S}/mouse4.toml", "--board", "0,0;12,0;12,12;0,12", "--set", "sensors[0].position=[2.0,2.0,0.0]", "--set", "sensors[1].position=[9.0,2.0,0.0]", "--set", "sensors[2].position=[9.0,9.0,0.0]", "--set", "sensors[3].position=[2.0,9.0,0.0]"}, 2, "--objective crlb-worst is infinite for the starting layout"},
      {"E-CLI-COLUMN", {"localize", "{S}/mouse4.toml", "--measurements", "{D}/nanneg.csv", "--column", "other"}, 2, "--column other: expected power or measured"},
      {"E-CLI-MAPS", {"simulate", "{S}/mouse4.toml", "--maps", "8", "--out", "{D}/maps"}, 2, "--maps needs --model raytrace"},
      {"E-CLI-MODELS", {"gap", "{S}/mouse4.toml", "--models", "cubic", "--out", "{D}/gap"}, 2, "--models: unknown model \"cubic\""},
      {"E-CLI-FORM", {"calibrate", "{S}/mouse4.toml", "--out", "{D}/m.json", "--form", "spline"}, 2, "--form spline: expected table or parametric"},
      {"E-CLI-BOARD", {"layout", "optimize", "{S}/mouse4.toml", "--board", "1,1"}, 2, "--board 1,1: a polygon needs at least 3 vertices"},
      {"E-CLI-BOARD-CROSSES", {"layout", "optimize", "{S}/mouse4.toml", "--board", "0,0;10,10;10,0;0,5"}, 2, "the outline crosses itself (the edge from vertex 1 meets the edge from vertex 3)"},
      {"E-LAYOUT-NO-FIT", {"layout", "optimize", "{S}/mouse4.toml", "--board", "0,0;0.4,0;0,0.4", "--global-evaluations", "0", "--restarts", "1", "--out", "{D}/fit.toml"}, 2, "--board: no layout of 4 sensors at least 0.5 cm apart was found inside the board"},
      {"E-CLI-SHAPE", {"mesh", "cube", "--out", "{D}/c.obj"}, 2, "SHAPE cube: cannot read mesh"},
      {"E-CLI-SHAPE-ASSET", {"mesh", "hand:middle", "--out", "{D}/h.obj"}, 2, "SHAPE hand:middle: an unknown built-in asset (built-ins: hand:left, hand:right)"},
      {"E-CLI-CAMERA", {"render", "{S}/mouse4.toml", "--out", "{D}/s.png", "--camera", "eye=1,2"}, 2, "--camera eye=1,2: expected three comma-separated numbers"},
      {"E-CLI-SUPERSAMPLE", {"render", "{S}/mouse4.toml", "--out", "{D}/s.png", "--width", "8000", "--supersample", "3"}, 2, "exceeds llvmpipe's 16384 pixels"},
      {"E-CLI-SHOW", {"render", "{S}/mouse4.toml", "--out", "{D}/s.png", "--show", "glow"}, 2, "--show: unknown overlay \"glow\""},
      {"E-CLI-POSITION", {"render", "{S}/mouse4.toml", "--out", "{D}/s.png", "--position", "7"}, 2, "--position 7: the scene has 1 sweep positions"},
      {"E-CLI-POSITION-NEGATIVE", {"plot", "irradiance", "{S}/mouse4-lambert.toml", "--out", "{D}/s.png", "--position", "-1"}, 2, "--position: must be >= 0 (got -1)"},
      {"E-CLI-PAIR", {"render", "{S}/mouse4.toml", "--out", "{D}/s.png", "--show", "spheroid", "--pair", "F1,F9"}, 2, "--pair F1,F9: no sensor named \"F9\""},
      {"E-CLI-COLOUR", {"render", "{S}/mouse4.toml", "--out", "{D}/s.png", "--background", "mauve"}, 2, "--background mauve: expected white, black, #rrggbb or r,g,b"},
      {"E-CLI-SIZE", {"plot", "layout", "{S}/mouse4.toml", "--out", "{D}/l.png", "--size", "big"}, 2, "--size big: expected WIDTHxHEIGHT"},
      {"E-CLI-SLICE", {"plot", "intensity", "{S}/mouse4.toml", "--out", "{D}/i.png", "--slice", "w=3"}, 2, "--slice w=3: expected x=V, y=V or z=V"},
      {"E-CLI-SLICE-RANGE", {"plot", "intensity", "{S}/mouse4.toml", "--out", "{D}/i.png", "--slice", "z=1e308"}, 2, "--slice z=1e308: out of range (within 1e6 m"},
      {"E-CLI-SLICE-BELOW", {"plot", "crlb", "{S}/mouse4.toml", "--out", "{D}/i.png", "--slice", "z=-3"}, 2, "slice z = -3 cm lies on or below the sensors' plane"},
      {"E-CLI-SLICE-DARK", {"plot", "intensity", "{S}/mouse4-lambert.toml", "--set", "simulation.model=\"raytrace\"", "--set", "emitter.cutoff_deg=5.0", "--out", "{D}/i.png", "--slice", "z=0.3", "--grid", "4"}, 2, "slice z = 0.3 cm: F1 -> F2 has no power at any cell above the sensors' plane"},
      {"E-CLI-IRRADIANCE", {"plot", "irradiance", "{S}/mouse4.toml", "--out", "{D}/i.png"}, 2, "irradiance maps need \"raytrace\""},
      {"E-CLI-GAP-DIR", {"plot", "gap", "{D}/no_gap_here"}, 2, "gap.csv: cannot open (run glint gap first)"},
      {"E-CLI-RESUME-OTHER-RUN", {"simulate", "{S}/mouse4.toml", "--out", "{D}/resume", "--resume"}, 2, "measurements.csv.journal: written by another run"},
  };
  return c;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Every path below `d` (files and folders), the commands' .err captures left out.
std::set<std::string> entriesBelow(const fs::path& d) {
  std::set<std::string> s;
  for (const auto& e : fs::recursive_directory_iterator(d)) {
    const std::string rel = fs::relative(e.path(), d).string();
    if (rel.size() < 4 || rel.compare(rel.size() - 4, 4, ".err") != 0) s.insert(rel);
  }
  return s;
}

class ErrorCatalogue : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST_P(ErrorCatalogue, ExitCodeAndMessage) {
  const Case& c = GetParam();
  // The resume case needs a journal of another run in its output folder.
  fs::create_directories(dir() / "resume");
  std::ofstream(dir() / "resume" / "measurements.csv.journal") << "glint-journal 1 another run\n1 10 0 0 0 0 0\n";
  std::ofstream(dir() / "resume" / "measurements.csv.partial") << "x";
  std::string cmd = quote(GLINT_EXE);
  for (std::string a : c.args) {
    for (const auto& [k, v] : {std::pair<std::string, std::string>{"{S}", std::string(GLINT_SOURCE_DIR) + "/scenes"},
                               std::pair<std::string, std::string>{"{D}", dir().string()}})
      for (auto at = a.find(k); at != std::string::npos; at = a.find(k)) a.replace(at, k.size(), v);
    cmd += " " + quote(a);
  }
  const fs::path err = dir() / (std::string(c.id) + ".err");
  cmd += " >/dev/null 2>" + quote(err.string());
  const std::set<std::string> before = entriesBelow(dir());
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st)) << c.id << ": crashed";
  const std::string e = slurp(err);
  EXPECT_EQ(WEXITSTATUS(st), c.code) << c.id << "\n" << e;
  EXPECT_NE(e.find(c.message), std::string::npos) << c.id << ": expected \"" << c.message << "\" in\n" << e;
  // Bad input writes nothing: no output files appear for the failing cases with --out.
  if (std::string(c.id) == "E-CLI-MAPS") {
    EXPECT_FALSE(fs::exists(dir() / "maps")) << "a usage error creates no --out folder";
  }
  // A failed command leaves nothing behind: no file, no folder, no lock file.
  if (c.code != 0) {
    for (const std::string& e : entriesBelow(dir())) {
      EXPECT_TRUE(before.count(e)) << c.id << " left " << e;
    }
  }
  if (c.code == 2) {
    EXPECT_FALSE(fs::exists(dir() / "maps" / "measurements.csv"));
    EXPECT_FALSE(fs::exists(dir() / "gap" / "gap.csv"));
    EXPECT_FALSE(fs::exists(dir() / "m.json"));
  }
}

INSTANTIATE_TEST_SUITE_P(Catalogue, ErrorCatalogue, ::testing::ValuesIn(cases()), [](const auto& info) {
  std::string n = info.param.id;
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
});

TEST(ErrorCatalogueDocs, EveryIdIsDocumentedAndEveryDocumentedIdIsTested) {
  const std::string doc = slurp(fs::path(GLINT_SOURCE_DIR) / "docs" / "errors.md");
  std::set<std::string> documented, tested;
  // Table rows "| `E-...` |" (no std::regex: GCC 12 warns falsely inside it under ASan).
  std::istringstream in(doc);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| `E-", 0) != 0 && line.rfind("| `W-", 0) != 0) continue;
    const auto end = line.find('`', 3);
    if (end != std::string::npos) documented.insert(line.substr(3, end - 3));
  }
  for (const auto& c : cases()) tested.insert(c.id);
  EXPECT_EQ(documented, tested);
}
