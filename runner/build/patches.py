"""Post-processing patches of rumoca's generated C sources and modelDescription.xml.

``kaxan build`` applies :data:`PATCHES`, in order, to every FMU after its normalisation
(runner/build/command.py). A patch edits rumoca's output only at *anchors*: exact texts (or
patterns) that must occur exactly as often as the patch expects. If rumoca's code changes
shape, the anchor is not found and the build stops with :class:`PatchError` naming the patch,
the file and the anchor, instead of shipping a half-patched FMU. What a patch adds beyond a
few lines lives in a C fragment under runner/build/csrc/fmi2 or csrc/fmi3, appended to model.c
(csrc/common holds those whose two versions differ only in the API's names).

Each patch has a note for upstreaming to rumoca; runner/build/PATCHES.md collects them (and
KaxanROV.UsersGuide.RumocaNotes summarises them for the model's users).

To add a patch: write ``def _my_patch(target: Target) -> None`` using :meth:`Target.replace`,
:meth:`Target.sub`, :meth:`Target.edit_function`, :meth:`Target.append_fragment` (each checks
its anchor), and register it in :data:`PATCHES` with the FMI versions it applies to, a
one-line summary and the upstream note. Conventions that keep FMU states correct:

* the instance struct stays plain data: a new field of ModelInstance is part of the FMU state
  (saved, restored and serialized by the "fmu-state" patch as bytes); what belongs to the
  instance and not to its state goes into ``KxEnvironment`` (model.h);
* names the patches add to the C code start with ``kx_`` (rumoca's start with ``rmc_``);
* a fragment that can fail logs through ``kx_log`` (the "api-guard" wrappers explain any
  fmi*Error that was not logged).
"""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

CSRC = Path(__file__).parent / "csrc"
MODEL_C = "sources/model.c"
MODEL_H = "sources/model.h"
FMI2, FMI3 = "2.0", "3.0"
#: a co-simulation step's integrator: rumoca's Dormand-Prince, or RKC (patch "chebyshev-steps")
INTEGRATORS = ("dopri5", "rkc")

# Log categories of every patched FMU: rumoca's two and the one the patches add.
CATEGORIES = (
    ("error", "Failures of the generated kernel and calls the FMU refuses (always logged)"),
    ("projection", "Algebraic projection sites whose fallback rate exceeds the reporting threshold"),
    ("step", "Co-simulation steps that needed more than 100 substeps (with loggingOn)"),
)


class PatchError(RuntimeError):
    """A patch's anchor is not in rumoca's output as expected (rumoca's code changed shape)."""


@dataclass
class Target:
    """One unpacked FMU being patched: its texts, modelDescription tree and facts the patches need.

    ``variables``: modelDescription name -> value reference; ``guid``: the GUID (FMI 2.0) or
    instantiationToken (FMI 3.0) the binary checks; ``flat``: rumoca's flat model (JSON).
    """

    fmu_dir: Path
    fmi: str
    flat: dict
    patch: str = ""
    integrator: str = INTEGRATORS[0]
    interpolate_inputs: bool = False
    texts: dict[str, str] = field(default_factory=dict)
    root: ET.Element | None = None

    def __post_init__(self) -> None:
        self.root = ET.parse(self.fmu_dir / "modelDescription.xml").getroot()

    # -- facts ----------------------------------------------------------------------------
    @property
    def major(self) -> str:
        return "2" if self.fmi == FMI2 else "3"

    @property
    def guid(self) -> str:
        return self.root.get("guid") if self.fmi == FMI2 else self.root.get("instantiationToken")

    def variables(self) -> dict[str, int]:
        """name -> value reference of every variable in modelDescription.xml."""
        nodes = self.root.iter("ScalarVariable") if self.fmi == FMI2 else self.root.find("ModelVariables")
        return {v.get("name"): int(v.get("valueReference")) for v in nodes}

    # -- texts ----------------------------------------------------------------------------
    def text(self, rel: str) -> str:
        if rel not in self.texts:
            self.texts[rel] = (self.fmu_dir / rel).read_text()
        return self.texts[rel]

    def _fail(self, rel: str, what: str) -> PatchError:
        return PatchError(f"patch '{self.patch}' (FMI {self.fmi}): {what} in {rel}. rumoca's generated "
                          "code changed shape: review the patch in runner/build/patches.py and its note "
                          "in runner/build/PATCHES.md before building with this rumoca.")

    def replace(self, rel: str, anchor: str, new: str, count: int = 1) -> None:
        """Replace the exact text ``anchor``, which must occur ``count`` times."""
        text = self.text(rel)
        found = text.count(anchor)
        if found != count:
            raise self._fail(rel, f"anchor {_short(anchor)!r} found {found} time(s), expected {count}")
        self.texts[rel] = text.replace(anchor, new)

    def require(self, rel: str, anchor: str, count: int = 1) -> None:
        """Check that rumoca's output still has ``anchor`` (a fact a fragment relies on)."""
        self.replace(rel, anchor, anchor, count)

    def sub(self, rel: str, pattern: str, repl, count: int | None = 1, flags: int = re.M) -> int:
        """re.sub with a check: exactly ``count`` matches (None: at least one); returns the number."""
        text = self.text(rel)
        new, found = re.subn(pattern, repl, text, flags=flags)
        if (count is not None and found != count) or found == 0:
            raise self._fail(rel, f"pattern {_short(pattern)!r} matched {found} time(s), "
                                  f"expected {count if count is not None else 'at least 1'}")
        self.texts[rel] = new
        return found

    def edit_function(self, rel: str, signature: str, edits: list[tuple[str, str, int]]) -> None:
        """Apply (anchor, new, count) edits inside the one function that starts with ``signature``."""
        text = self.text(rel)
        if text.count(signature) != 1:
            raise self._fail(rel, f"function {_short(signature)!r} found {text.count(signature)} time(s)")
        start = text.index(signature)
        end = _body_end(text, text.index("{", start))
        body = text[start:end]
        for anchor, new, count in edits:
            found = body.count(anchor)
            if found != count:
                raise self._fail(rel, f"anchor {_short(anchor)!r} found {found} time(s) in "
                                      f"{_short(signature)}, expected {count}")
            body = body.replace(anchor, new)
        self.texts[rel] = text[:start] + body + text[end:]

    def fragment(self, name: str, **values: str) -> str:
        """A C fragment of csrc/fmi<major>/, or of csrc/common/ (one text for both versions, whose
        @FMI@, @INSTANCE@ and @GET_FLOAT@ name the version's API), with @KEY@ placeholders filled in."""
        own = CSRC / f"fmi{self.major}" / name
        text = (own if own.is_file() else CSRC / "common" / name).read_text()
        values = {"FMI": f"fmi{self.major}", "INSTANCE": "fmi2Component" if self.major == "2" else "fmi3Instance",
                  "GET_FLOAT": "fmi2GetReal" if self.major == "2" else "fmi3GetFloat64", **values}
        for key, value in values.items():
            text = text.replace(f"@{key}@", value)
        left = re.findall(r"@[A-Z_]+@", text)
        if left:
            raise PatchError(f"patch '{self.patch}': fragment {name} has unfilled {', '.join(left)}")
        return text

    def append_fragment(self, name: str, **values: str) -> None:
        self.texts[MODEL_C] = self.text(MODEL_C).rstrip("\n") + "\n\n" + self.fragment(name, **values)

    def write(self) -> None:
        for rel, text in self.texts.items():
            (self.fmu_dir / rel).write_text(text)
        write_model_description(self.root, self.fmu_dir / "modelDescription.xml")


def write_model_description(root: ET.Element, path: Path) -> None:
    """Write modelDescription.xml the one way every build step does (reproducible bytes)."""
    tree = ET.ElementTree(root)
    ET.indent(tree, space="  ")
    tree.write(path, encoding="UTF-8", xml_declaration=True)
    with open(path, "a") as f:
        f.write("\n")


def _short(text: str, limit: int = 90) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _body_end(text: str, brace: int) -> int:
    """Index just past the '}' that closes the '{' at ``brace``."""
    depth = 0
    for i in range(brace, len(text)):
        if text[i] == "{":
            depth += 1
        elif text[i] == "}":
            depth -= 1
            if depth == 0:
                return i + 1
    raise PatchError("unbalanced braces in generated C")


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


# ---------------------------------------------------------------------------------------------
# instance-environment: KxEnvironment in ModelInstance (model.h)
# ---------------------------------------------------------------------------------------------
def _instance_environment(t: Target) -> None:
    names = ", ".join(_c_string(n) for n, _ in CATEGORIES)
    environment = f"""
/* kaxan-build patch "instance-environment": what belongs to this instance, not to its FMU
   state. Everything else in ModelInstance is the FMU state (plain data). */
#define KX_CATEGORY_COUNT {len(CATEGORIES)}
#define KX_CATEGORY_NAMES {{{names}}}
#define KX_CATEGORY_LIST {_c_string(", ".join(n for n, _ in CATEGORIES))}
typedef struct {{
    char instance_name[256];          /* fmi2Instantiate's instanceName (FMI 2.0 log messages) */
    bool category_on[KX_CATEGORY_COUNT];   /* loggingOn per log category */
    uint64_t messages;                /* messages logged: a failing call that logged none gets one */
}} KxEnvironment;
"""
    t.replace(MODEL_H, f"#define FMI_EXPORT FMI{t.major}_Export\n",
              f"#define FMI_EXPORT FMI{t.major}_Export\n{environment}")
    t.replace(MODEL_H, "} ModelInstance;", "KxEnvironment kx; } ModelInstance;")
    # the lifecycle states the fragments name (kx_mode_name) must be rumoca's
    t.require(MODEL_H, "enum ModelState { MODEL_INSTANTIATED, MODEL_INITIALIZATION, MODEL_EVENT, "
                       "MODEL_CONTINUOUS, MODEL_STEP, MODEL_TERMINATED };")


# ---------------------------------------------------------------------------------------------
# logging: instance name, categories, loggingOn (RMC_LOG / RMC_LOG_AT -> kx_log)
# ---------------------------------------------------------------------------------------------
_RUMOCA_LOG = {
    FMI2: ('#define RMC_LOG(m, message) do { if ((m)->callbacks.logger) (m)->callbacks.logger('
           '(m)->callbacks.componentEnvironment, "Rumoca", fmi2Error, "error", "%s", (message)); } while (0)\n'
           '#define RMC_LOG_AT(m, category, message) do { if ((m)->callbacks.logger) (m)->callbacks.logger('
           '(m)->callbacks.componentEnvironment, "Rumoca", fmi2Warning, (category), "%s", (message)); } while (0)\n'),
    FMI3: ('#define RMC_LOG(m, message) do { if ((m)->logger) (m)->logger((m)->environment, fmi3Error, '
           '"error", (message)); } while (0)\n'
           '#define RMC_LOG_AT(m, category, message) do { if ((m)->logger) (m)->logger((m)->environment, '
           'fmi3Warning, (category), (message)); } while (0)\n'),
}


def _variable_names(t: Target) -> str:
    """C initializer: value reference -> name (NULL where no variable has that reference)."""
    by_vr = {vr: name for name, vr in t.variables().items()}
    size = max(by_vr) + 1 if by_vr else 1
    items = [_c_string(by_vr[i]) if i in by_vr else "NULL" for i in range(size)]
    lines = [", ".join(items[i:i + 8]) for i in range(0, len(items), 8)]
    return "{ \\\n    " + ", \\\n    ".join(lines) + " }"


def _logging(t: Target) -> None:
    s = f"fmi{t.major}"
    declarations = f"""/* kaxan-build patch "logging": rumoca's messages go through kx_log (csrc/{s}/logging.c). */
#define KX_GUID {_c_string(t.guid)}
#define KX_VARIABLE_NAMES {_variable_names(t)}
static void kx_log(ModelInstance* m, {s}Status status, const char* category, const char* format, ...);
#define RMC_LOG(m, message) kx_log((m), {s}Error, "error", "%s", (message))
#define RMC_LOG_AT(m, category, message) kx_log((m), {s}Warning, (category), "%s", (message))
"""
    t.replace(MODEL_C, _RUMOCA_LOG[t.fmi], declarations)
    t.append_fragment("logging.c")
    categories = t.root.find("LogCategories")
    if categories is None:
        raise PatchError(f"patch '{t.patch}': modelDescription.xml has no LogCategories")
    categories[:] = [ET.Element("Category", name=n, description=d) for n, d in CATEGORIES]


# ---------------------------------------------------------------------------------------------
# init-only-parameters: parameters that only set start values are fixed, not tunable
# ---------------------------------------------------------------------------------------------
def _references(node, found: set[str]) -> set[str]:
    """Every variable name a flat-model expression tree refers to."""
    if isinstance(node, dict):
        ref = node.get("VarRef")
        if isinstance(ref, dict) and isinstance(ref.get("name"), dict):
            found.add(ref["name"].get("name"))
        for value in node.values():
            _references(value, found)
    elif isinstance(node, list):
        for value in node:
            _references(value, found)
    return found


def init_only_parameters(flat: dict) -> set[str]:
    """Parameters whose only use is a start value or an initial equation (directly or through
    other parameters' bindings): changing them after initialisation changes nothing."""
    variables = flat["variables"]
    is_parameter = {n for n, v in variables.items()
                    if isinstance(v.get("variability"), dict) and "Parameter" in v["variability"]}

    def closure(roots: set[str]) -> set[str]:
        seen, todo = set(), [n for n in roots if n in is_parameter]
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            todo += [n for n in _references(variables[name].get("binding"), set()) if n in is_parameter]
        return seen

    dynamic = set()
    for key in ("equations", "structured_equations", "algorithms", "when_chains", "assert_equations"):
        _references(flat.get(key), dynamic)
    for name, v in variables.items():
        if name not in is_parameter:
            _references(v.get("binding"), dynamic)
    initial = set()
    for key in ("initial_equations", "initial_structured_equations", "initial_algorithms"):
        _references(flat.get(key), initial)
    for v in variables.values():
        _references(v.get("start"), initial)
    return closure(initial) - closure(dynamic)


_TABLE_ENTRY = r"\{RMC_COLUMN_\w+, RMC_KIND_\w+, RMC_ACCESS_\w+, [01], \d+(?:, \d+)?\}"


def _init_only_parameters(t: Target) -> None:
    base = {re.sub(r"\[.*$", "", n) for n in init_only_parameters(t.flat)}
    nodes = list(t.root.iter("ScalarVariable") if t.fmi == FMI2 else t.root.find("ModelVariables"))
    fixed = [v for v in nodes if v.get("causality") == "parameter" and v.get("variability") == "tunable"
             and re.sub(r"\[.*$", "", v.get("name")) in base]
    text = t.text(MODEL_C)
    head = "static const RmcValueReference rmc_value_references[] = {"
    if text.count(head) != 1:
        raise t._fail(MODEL_C, f"value-reference table {head!r} not found once")
    start = text.index(head) + len(head)
    end = text.index("\n};", start)
    entries = re.findall(_TABLE_ENTRY, text[start:end])
    if len(entries) != max(t.variables().values()) + 1:
        raise t._fail(MODEL_C, f"value-reference table has {len(entries)} entries for "
                               f"{max(t.variables().values()) + 1} value references")
    for v in fixed:
        vr = int(v.get("valueReference"))
        if ", RMC_ACCESS_TUNABLE_PARAMETER, " not in entries[vr]:
            raise t._fail(MODEL_C, f"table entry {vr} ({v.get('name')}) is {entries[vr]}, "
                                   "not a tunable parameter")
        entries[vr] = entries[vr].replace("RMC_ACCESS_TUNABLE_PARAMETER", "RMC_ACCESS_PARAMETER")
        v.set("variability", "fixed")
    rows = [", ".join(entries[i:i + 6]) for i in range(0, len(entries), 6)]
    table = "\n    " + ",\n    ".join(rows) + ","
    t.texts[MODEL_C] = text[:start] + table + text[end:]
    t.fixed_parameters = [v.get("name") for v in fixed]


# ---------------------------------------------------------------------------------------------
# initial-states: Initialization Mode reads the states at their start values
# ---------------------------------------------------------------------------------------------
_INITIAL = "if (m->state == MODEL_INITIALIZATION && rmc_apply_updates(m, true) < 0) "


def _initial_states(t: Target) -> None:
    """rumoca assigns a state whose start reads a parameter (``eta(start = eta_start)``) only in
    fmi2ExitInitializationMode (``rmc_apply_updates(m, true)``); before that the getters
    compute every output from the states' initial zeros. The value getters and
    Get(Continuous)States now apply the start values first while in Initialization Mode."""
    s = f"fmi{t.major}"
    mark = '/* kaxan-build patch "initial-states" */ '
    if t.fmi == FMI2:
        t.edit_function(MODEL_C, "static fmi2Status rmc_get_numeric(ModelInstance* m, const RmcValueReference* ref, "
                                 "double* value) {", [
            ("    if (settle_values(m) != fmi2OK) return fmi2Error;\n",
             f"    {mark}{_INITIAL}return fmi2Error;\n    if (settle_values(m) != fmi2OK) return fmi2Error;\n", 1)])
        states = "for (size_t i = 0; i < nx; ++i) x[i] = m->y[i]; return fmi2OK; }"
    else:
        t.edit_function(MODEL_C, "static const double* rmc_numeric_source(ModelInstance* m, "
                                 "const RmcValueReference* ref) {", [
            ("    if (settle_values(m) != fmi3OK) return NULL;\n",
             f"    {mark}{_INITIAL}return NULL;\n    if (settle_values(m) != fmi3OK) return NULL;\n", 1)])
        states = "for(size_t k=0;k<nx;++k)x[k]=m->y[k]; return fmi3OK; }"
    t.edit_function(MODEL_C, f"FMI_EXPORT {s}Status {s}GetContinuousStates(", [
        (states, f"{_INITIAL}return {s}Error; {states}", 1)])


# ---------------------------------------------------------------------------------------------
# substep-budget: no endless Discard (csrc/common/substeps.c)
# ---------------------------------------------------------------------------------------------
def _substep_budget(t: Target) -> None:
    s = f"fmi{t.major}"
    signature = f"static {s}Status integrate_dopri5(ModelInstance* m, double start, double step) {{"
    evaluate_failed = (f"{{ kx_step_failed(m, start, step, m->time, h, STATE_LEN, attempt, "
                       f"\"the model equations could not be evaluated\"); return {s}Error; }}")
    t.edit_function(MODEL_C, signature, [
        ("    bool start_derivative = false;\n",
         "    bool start_derivative = false;\n"
         "    const unsigned long budget = kx_substep_budget(step); /* kaxan-build patch substep-budget */\n"
         "    unsigned long rejected = 0, attempt = 0; size_t worst = STATE_LEN;\n", 1),
        ("    for (unsigned long attempt = 0; t < end; ++attempt) {", "    for (; t < end; ++attempt) {", 1),
        (f'if (attempt >= 100000UL) {{ RMC_LOG(m, "Co-Simulation step exceeded its substep budget"); '
         f'return {s}Discard; }}',
         f'if (attempt >= budget) {{ kx_step_failed(m, start, step, t, h, worst, attempt, "the '
         f'error-controlled substeps did not reach the end of the step"); return {s}Error; }}', 1),
        (f'if (!(h > 0.0) || t + h == t) {{ RMC_LOG(m, "Co-Simulation substep underflowed"); '
         f'return {s}Discard; }}',
         f'if (!(h > 0.0) || t + h == t) {{ kx_step_failed(m, start, step, t, h, worst, attempt, '
         f'"the substep size underflowed"); return {s}Error; }}', 1),
        (f"if (evaluate_derivatives(m) != {s}OK) return {s}Error;",
         f"if (evaluate_derivatives(m) != {s}OK) {evaluate_failed}", 2),
        ("        double error = 0.0;\n", "        double error = 0.0; worst = STATE_LEN;\n", 1),
        ("error = isfinite(ratio) ? fmax(error, ratio) : INFINITY;",
         "const double largest = error; error = isfinite(ratio) ? fmax(error, ratio) : INFINITY; "
         "if (error > largest) worst = i;", 1),
        ("            for (size_t i = 0; i < n; ++i) m->y[i] = y0[i];\n            m->time = t;\n",
         "            for (size_t i = 0; i < n; ++i) m->y[i] = y0[i];\n            m->time = t;\n"
         "            ++rejected;\n", 1),
        ("    m->time = end;\n    return settle_assertion_event(m);",
         "    m->time = end;\n    kx_step_done(m, start, step, attempt, rejected);\n"
         "    return settle_assertion_event(m);", 1),
    ])
    declarations = (
        "/* kaxan-build patch \"substep-budget\" (csrc/common/substeps.c) */\n"
        "static unsigned long kx_substep_budget(double step);\n"
        "static void kx_step_failed(ModelInstance* m, double start, double step, double t, double h, "
        "size_t worst, unsigned long attempts, const char* reason);\n"
        "static void kx_step_done(ModelInstance* m, double start, double step, unsigned long attempts, "
        "unsigned long rejected);\n")
    t.replace(MODEL_C, signature, declarations + signature)
    t.replace(MODEL_C, "A communication step whose substep underflows or which attempts more\n"
                       "     than 100000 substeps returns Discard;",
              "A communication step whose substep underflows or which exhausts its\n"
              "     substep budget returns Error (kaxan-build patch substep-budget);")
    t.append_fragment("substeps.c")


# ---------------------------------------------------------------------------------------------
# api-guard: every exported function wrapped, every fmi*Error explained (csrc/fmi*/guard.c)
# ---------------------------------------------------------------------------------------------
@dataclass
class _Function:
    name: str
    returns: str
    params: str
    unsupported: bool      # rumoca's body never touches the instance: a stub


_DEFINITION = re.compile(r"^FMI_EXPORT (fmi[23]Status|fmi2Component|fmi3Instance) (fmi[23]\w+)\(([^)]*)\)\s*\{", re.M)
_MACRO = re.compile(r"^#define (\w+)\(([^)]*)\) \\\n((?:.*\\\n)*.*\n)", re.M)
_MACRO_DEFINITION = re.compile(r"FMI_EXPORT (fmi[23]Status) (fmi[23]\w+)##(\w+)\(([^)]*)\)")

# Functions whose wrapper is written by hand in the fragments, or which the fragments replace.
_HANDWRITTEN = {FMI2: {"fmi2Instantiate"},
                FMI3: {"fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation"}}
_REPLACED = {
    FMI2: {"fmi2SetDebugLogging", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
           "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate"},
    FMI3: {"fmi3SetDebugLogging", "fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState",
           "fmi3SerializedFMUStateSize", "fmi3SerializeFMUState", "fmi3DeserializeFMUState"},
}


def _parameter_names(params: str) -> list[str]:
    names = []
    for part in params.split(","):
        match = re.search(r"(\w+)\s*(?:\[\s*\])?\s*$", part.strip())
        if not match:
            raise PatchError(f"cannot read the parameter {part!r}")
        names.append(match.group(1))
    return names


def _exported(t: Target) -> list[_Function]:
    """rumoca's exported functions (plain and macro-generated) that return a status/instance."""
    text = t.text(MODEL_C)
    functions = []
    for match in _DEFINITION.finditer(text):
        body = text[match.end() - 1:_body_end(text, match.end() - 1)]
        functions.append(_Function(match.group(2), match.group(1), match.group(3),
                                   "ModelInstance" not in body))
    for macro in _MACRO.finditer(text):
        params = [p.strip() for p in macro.group(2).split(",")]
        defined = list(_MACRO_DEFINITION.finditer(macro.group(3)))
        if not defined:
            continue
        for invocation in re.finditer(rf"^{macro.group(1)}\((.*)\)\s*$", text, re.M):
            args = dict(zip(params, _split_arguments(invocation.group(1))))
            for d in defined:
                segment = macro.group(3)[d.start():]
                stop = segment.find("FMI_EXPORT", 1)
                body = segment[: stop if stop > 0 else len(segment)]
                signature = re.sub(r"\b(\w+)\b", lambda w: args.get(w.group(1), w.group(1)), d.group(4))
                functions.append(_Function(d.group(2) + args[d.group(3)], d.group(1), signature,
                                           "ModelInstance" not in body))
    return functions


def _split_arguments(text: str) -> list[str]:
    """Macro arguments split at the commas outside parentheses."""
    args, depth, current = [], 0, ""
    for ch in text:
        if ch == "," and depth == 0:
            args.append(current.strip())
            current = ""
            continue
        depth += {"(": 1, ")": -1}.get(ch, 0)
        current += ch
    return args + [current.strip()]


def _wrapper(t: Target, f: _Function, explainers: set[str]) -> str:
    names = _parameter_names(f.params)
    s = f"fmi{t.major}"
    if f.unsupported:
        explain = f'kx_unsupported(kx_m, "{f.name}");'
    elif f"kx_explain_{f.name}" in explainers:
        explain = f"kx_explain_{f.name}(kx_m{''.join(', ' + n for n in names[1:])});"
    else:
        explain = f'kx_explain(kx_m, "{f.name}");'
    return (f"FMI_EXPORT {f.returns} {f.name}({f.params}) {{\n"
            f"    ModelInstance* kx_m = (ModelInstance*){names[0]};\n"
            f"    const uint64_t kx_before = kx_m ? kx_m->kx.messages : 0;\n"
            f"    const {s}Status kx_status = kx_rumoca_{f.name}({', '.join(names)});\n"
            f"    if ((kx_status == {s}Error || kx_status == {s}Fatal) && kx_m && kx_m->kx.messages == kx_before) {explain}\n"
            f"    return kx_status;\n"
            f"}}\n")


def _remove_function(t: Target, name: str) -> None:
    text = t.text(MODEL_C)
    matches = list(re.finditer(rf"^FMI_EXPORT \w+ {name}\(", text, re.M))
    if len(matches) != 1:
        raise t._fail(MODEL_C, f"definition of {name} found {len(matches)} time(s)")
    start = matches[0].start()
    end = _body_end(text, text.index("{", start))
    if text[end:end + 1] == "\n":
        end += 1
    t.texts[MODEL_C] = text[:start] + text[end:]


def _api_guard(t: Target) -> None:
    functions = {f.name: f for f in _exported(t)}
    for name in _HANDWRITTEN[t.fmi] | _REPLACED[t.fmi]:
        if name not in functions:
            raise t._fail(MODEL_C, f"exported function {name} not found")
    for name in sorted(_REPLACED[t.fmi]):
        _remove_function(t, name)
    # Wrapped: every function answering a status, and the instantiate functions written by hand
    # (fmi3InstantiateScheduledExecution, a stub returning NULL, stays rumoca's).
    wrapped = {f.name for f in functions.values() if f.name not in _REPLACED[t.fmi]
               and (f.returns.endswith("Status") or f.name in _HANDWRITTEN[t.fmi])}
    t.sub(MODEL_C, r"^FMI_EXPORT (fmi[23]Status|fmi2Component|fmi3Instance) (fmi[23]\w+)\(",
          lambda m: (f"static {m.group(1)} kx_rumoca_{m.group(2)}(" if m.group(2) in wrapped
                     else m.group(0)), count=None)
    t.sub(MODEL_C, r"FMI_EXPORT (fmi[23]Status) (fmi[23]\w+)##", r"static \1 kx_rumoca_\2##", count=None)
    leftover = re.findall(r"^FMI_EXPORT fmi[23]Status (fmi[23]\w+)\(", t.text(MODEL_C), re.M)
    if leftover:
        raise t._fail(MODEL_C, f"exported functions left unwrapped: {', '.join(leftover)}")
    guard = t.fragment("guard.c")
    explainers = set(re.findall(r"static void (kx_explain_fmi[23]\w+)\(", guard))
    explainers |= {f"kx_explain_fmi{t.major}Get{n}" for n in re.findall(r"^KX_EXPLAIN_GET\((\w+),", guard, re.M)}
    explainers |= {f"kx_explain_fmi{t.major}Set{n}" for n in re.findall(r"^KX_EXPLAIN_SET\((\w+),", guard, re.M)}
    unknown = {e.removeprefix("kx_explain_") for e in explainers} - set(functions)
    if unknown:
        raise PatchError(f"patch '{t.patch}': guard.c explains functions rumoca does not export: "
                         f"{', '.join(sorted(unknown))}")
    t.append_fragment("guard.c")
    generated = [_wrapper(t, functions[name], explainers) for name in
                 sorted(wrapped - _HANDWRITTEN[t.fmi], key=list(functions).index)]
    t.texts[MODEL_C] += ("\n/* ---- kaxan-build patch \"api-guard\": generated wrappers (runner/build/patches.py) ---- */\n"
                         + "".join(generated))


# ---------------------------------------------------------------------------------------------
# fmu-state: Get/Set/Free and (De)Serialize of the plain-data instance (csrc/fmi*/state.c)
# ---------------------------------------------------------------------------------------------
_NO_TEXTS = ("static inline bool rmc_own_text(ModelInstance* dst, const ModelInstance* src) "
             "{ (void)dst; (void)src; return true; }")


def _fmu_state(t: Target) -> None:
    # Serializing bytes is only right while the instance owns no texts (no String variables).
    t.require(MODEL_C, _NO_TEXTS)
    t.append_fragment("state.c")
    for interface in ("ModelExchange", "CoSimulation"):
        node = t.root.find(interface)
        if node is None:
            continue
        if t.fmi == FMI2:
            node.set("canGetAndSetFMUstate", "true")
            node.set("canSerializeFMUstate", "true")
        else:
            node.set("canGetAndSetFMUState", "true")
            node.set("canSerializeFMUState", "true")


# ---------------------------------------------------------------------------------------------
# settle-cache: one settle per change of the instance, not one per value reference
# ---------------------------------------------------------------------------------------------
_PLAN = re.compile(r"static const RmcStep (rmc_steps_refresh_\w+)\[(\d+)\] = \{\n(.*?)\n\};", re.S)


def explicit_plans(t: Target) -> None:
    """Check that settling is a pure function of (time, states, parameters, inputs): every refresh
    plan of rumoca's output is straight assignments (no algebraic projection, whose iterations
    start from the values the last settle left) and the continuous-time seed is rumoca's no-op.
    The settle-cache and derivative-reuse patches are only valid then.  (The derivatives may read
    the time: it only changes in calls that clear the cache, and derivative-reuse checks it.)"""
    text = t.text(MODEL_C)
    plans = _PLAN.findall(text)
    for what in ("derivative_values", "algebraics"):
        head = f"static fmi{t.major}Status refresh_{what}(ModelInstance* m) {{"
        if text.count(head) != 1:
            raise t._fail(MODEL_C, f"function refresh_{what} found {text.count(head)} time(s)")
        start = text.index(head)
        body = " ".join(text[start + len(head):_body_end(text, start + len(head) - 1) - 1].split())
        if not (body == "return refresh_parameters(m);"
                or re.fullmatch(rf"return rmc_refresh\(m, rmc_steps_refresh_{what}, \d+, NULL, 0\);", body)):
            raise PatchError(
                f"patch '{t.patch}' (FMI {t.fmi}): refresh_{what} in {MODEL_C} is not a plain refresh "
                f"plan ({_short(body, 70)!r}): rumoca projects an algebraic loop of the model, and "
                "settling again could change the last bits of an iterated value. Write the model "
                "without the loop (KaxanROV.UsersGuide.RumocaNotes) or build without the patches that "
                "rely on it (kaxan build --skip-patch settle-cache --skip-patch derivative-reuse "
                "--skip-patch last-stage-settle).")
    for name, _, body in plans:
        kinds = re.findall(r"\{ (\d+),", body)
        if any(k != "0" for k in kinds):
            raise PatchError(
                f"patch '{t.patch}' (FMI {t.fmi}): {name} in {MODEL_C} has algebraic projection steps "
                "(the model has an algebraic loop): settling again could change the last bits of "
                "an iterated value, so cached values would not be the unpatched FMU's. Write the "
                "model without the loop (KaxanROV.UsersGuide.RumocaNotes) or review the patch.")
    t.require(MODEL_C, "static inline void rmc_seed_commit(ModelInstance* m) { (void)m; }")
    # The derivatives may read m->time (KaxanROV's Gauss-Markov current is a function of time):
    # the time changes only in calls that clear the cache (a step, fmi*SetTime, a restored
    # state), and derivative-reuse keeps a derivative only for a step that starts at the time it
    # was computed at.


def _generated_sources(t: Target) -> list[str]:
    return [f"sources/{p.name}" for p in sorted((t.fmu_dir / "sources").glob("*.c"))]


def _settle_cache(t: Target) -> None:
    s = f"fmi{t.major}"
    explicit_plans(t)
    # the flags are FMU state (plain data); the counts belong to the instance
    t.replace(MODEL_H, "KxEnvironment kx; } ModelInstance;",
              "bool kx_settled; bool kx_derivatives_settled; bool kx_has_start_derivative; "
              "double kx_start_derivative[STATE_LEN]; /* kaxan-build settle-cache, derivative-reuse */\n"
              "KxEnvironment kx; } ModelInstance;")
    t.replace(MODEL_H, "    uint64_t messages;                /* messages logged: a failing call that logged none gets one */\n",
              "    uint64_t messages;                /* messages logged: a failing call that logged none gets one */\n"
              "    uint64_t settles;                 /* settles of the values (settle-cache) */\n"
              "    uint64_t evaluations;             /* evaluations of the derivatives */\n")
    t.replace(MODEL_C,
              f"static {s}Status settle_values(ModelInstance* m) {{\n"
              f"    if (refresh_algebraics(m) != {s}OK) return {s}Error;\n"
              f"    return m->assertions_initialized ? check_assertions(m) : {s}OK;\n}}\n",
              "/* kaxan-build patch \"settle-cache\" (csrc/common/cache.c) */\n"
              f"static void kx_invalidate(ModelInstance* m, bool keep_start);\n"
              f"static {s}Status kx_settled_derivatives(ModelInstance* m);\n"
              f"static {s}Status settle_values(ModelInstance* m) {{\n"
              f"    if (m->kx_settled) return {s}OK;\n"
              f"    ++m->kx.settles;\n"
              f"    if (refresh_algebraics(m) != {s}OK) return {s}Error;\n"
              f"    const {s}Status kx_status = m->assertions_initialized ? check_assertions(m) : {s}OK;\n"
              f"    m->kx_settled = kx_status == {s}OK;\n"
              f"    return kx_status;\n}}\n")
    t.replace(MODEL_C, f"static {s}Status evaluate_derivatives(ModelInstance* m) {{\n",
              f"static {s}Status evaluate_derivatives(ModelInstance* m) {{\n    ++m->kx.evaluations;\n")
    if t.fmi == FMI2:
        t.replace(MODEL_C, "case RMC_COLUMN_DERIVATIVE: if (evaluate_derivatives(m) != fmi2OK) return fmi2Error;",
                  "case RMC_COLUMN_DERIVATIVE: if (kx_settled_derivatives(m) != fmi2OK) return fmi2Error;")
    else:
        t.replace(MODEL_C, "case RMC_COLUMN_DERIVATIVE: return evaluate_derivatives(m) == fmi3OK ? m->derivative : NULL;",
                  "case RMC_COLUMN_DERIVATIVE: return kx_settled_derivatives(m) == fmi3OK ? m->derivative : NULL;")
    # restoring an FMU state (fmu-state patch) brings other values: settle again
    t.sub(MODEL_C, r"(static void kx_copy_state\(ModelInstance\* dst, const ModelInstance\* src\) \{\n(?:.*\n)*?"
                   r"    memmove\(dst, src, sizeof\(ModelInstance\)\);\n.*\n)\}",
          r"\1    kx_invalidate(dst, false);   /* kaxan-build patch settle-cache */\n}")
    # a numeric setter forgets them only when it changes a value (the runner sets every input
    # before every step, mostly to the value it had)
    if t.fmi == FMI2:
        t.replace(MODEL_C, "        (ref->column == RMC_COLUMN_Y ? m->y : m->p)[ref->index] = STORE; \\\n",
                  "        { double* kx_target = &(ref->column == RMC_COLUMN_Y ? m->y : m->p)[ref->index]; "
                  "const double kx_old = *kx_target; *kx_target = STORE; "
                  "if (memcmp(&kx_old, kx_target, sizeof kx_old) != 0) kx_invalidate(m, false); } \\\n")
    else:
        t.replace(MODEL_C, "        for (size_t j = 0; j < ref->count; ++j) { Type value = values[cursor++]; "
                           "target[ref->base + j] = STORE; } \\\n",
                  "        for (size_t j = 0; j < ref->count; ++j) { Type value = values[cursor++]; "
                  "const double kx_old = target[ref->base + j]; target[ref->base + j] = STORE; "
                  "if (memcmp(&kx_old, &target[ref->base + j], sizeof kx_old) != 0) kx_invalidate(m, false); } \\\n")
    numeric_setters = {f"{s}Set{name}" for name in re.findall(r"^RMC_SET_NUMERIC\((\w+),", t.text(MODEL_C), re.M)}
    if not numeric_setters:
        raise t._fail(MODEL_C, "no RMC_SET_NUMERIC setters found")
    # every other generated wrapper but the getters forgets the settled values before rumoca
    # runs; fmi*DoStep keeps the derivative it may start from (derivative-reuse)
    marker = f"/* ---- kaxan-build patch \"api-guard\": generated wrappers (runner/build/patches.py) ---- */\n"
    text = t.text(MODEL_C)
    if text.count(marker) != 1:
        raise t._fail(MODEL_C, "the api-guard wrappers (their marker comment) not found once")
    head, wrappers = text.split(marker)

    def hook(match: re.Match) -> str:
        name = match.group(2)
        if re.match(r"fmi[23]Get", name) or name in numeric_setters:
            return match.group(0)
        keep = "true" if name == f"{s}DoStep" else "false"
        return f"    if (kx_m) kx_invalidate(kx_m, {keep});   /* settle-cache */\n" + match.group(0)

    wrappers, hooked = re.subn(rf"^(    const {s}Status kx_status = kx_rumoca_({s}\w+)\()", hook, wrappers, flags=re.M)
    if hooked < 10 or f"kx_invalidate(kx_m, true)" not in wrappers:
        raise t._fail(MODEL_C, f"the api-guard wrappers have an unexpected shape ({hooked} wrappers, "
                               f"{s}DoStep among them: {'kx_invalidate(kx_m, true)' in wrappers})")
    t.texts[MODEL_C] = head + marker + wrappers
    t.append_fragment("cache.c")


# ---------------------------------------------------------------------------------------------
# derivative-reuse: a communication step starts from the derivative the last one ended on
# ---------------------------------------------------------------------------------------------
def _derivative_reuse(t: Target) -> None:
    s = f"fmi{t.major}"
    t.require(MODEL_C, "static void kx_invalidate(ModelInstance* m, bool keep_start);")   # settle-cache first
    # A model whose equations read the time (KaxanROV's Gauss-Markov current) may only reuse a
    # derivative at the very time it was computed at; a master's communication point can differ
    # from the FMU's own time in the last bits (fmpy sessions step at k*h).  The equations' reads
    # of the time go through kx_read_time, which notes them: a step in which none happened (the
    # variation off: rumoca evaluates the branch lazily) reuses whatever the master's clock says.
    start = t.text(MODEL_C).index(f"static {s}Status evaluate_derivatives(ModelInstance* m) {{")
    body = t.text(MODEL_C)[start:_body_end(t.text(MODEL_C), t.text(MODEL_C).index("{", start))]
    if "m->time" in body:
        raise t._fail(MODEL_C, "evaluate_derivatives reads m->time itself: the time reads of the "
                               "equations are expected in the generated rmc_*.c sources")
    t.replace(MODEL_H, "double kx_start_derivative[STATE_LEN]; /* kaxan-build settle-cache, derivative-reuse */",
              "double kx_start_derivative[STATE_LEN]; /* kaxan-build settle-cache, derivative-reuse */ "
              "bool kx_time_read; bool kx_start_derivative_timed;")
    t.replace(MODEL_H, "KxEnvironment kx; } ModelInstance;",
              "KxEnvironment kx; } ModelInstance;\n"
              "/* kaxan-build patch derivative-reuse: the equations' reads of the time */\n"
              "static inline double kx_read_time(ModelInstance* m) { m->kx_time_read = true; return m->time; }")
    for rel in _generated_sources(t):
        if rel != MODEL_C and "m->time" in t.text(rel):
            t.texts[rel] = t.text(rel).replace("m->time", "kx_read_time(m)")
    signature = f"static {s}Status integrate_dopri5(ModelInstance* m, double start, double step) {{"
    t.edit_function(MODEL_C, signature, [
        ("    bool start_derivative = false;\n",
         "    bool start_derivative = false;\n"
         "    if (m->kx_has_start_derivative && (!m->kx_start_derivative_timed || start == m->time)) {"
         "   /* kaxan-build patch derivative-reuse */\n"
         "        for (size_t i = 0; i < n; ++i) k[0][i] = m->kx_start_derivative[i];\n"
         "        start_derivative = true;\n"
         "    }\n"
         "    m->kx_has_start_derivative = false;\n"
         "    m->kx_time_read = false;\n", 1),
        ("            for (size_t i = 0; i < n; ++i) k[0][i] = k[6][i];\n",
         "            for (size_t i = 0; i < n; ++i) k[0][i] = k[6][i];\n", 1),
        ("    m->time = end;\n    kx_step_done(m, start, step, attempt, rejected);\n",
         "    m->time = end;\n    kx_step_done(m, start, step, attempt, rejected);\n"
         "    for (size_t i = 0; i < n; ++i) m->kx_start_derivative[i] = k[0][i];   /* derivative-reuse */\n"
         "    m->kx_has_start_derivative = true;\n"
         "    m->kx_start_derivative_timed = m->kx_time_read;\n", 1),
    ])


# ---------------------------------------------------------------------------------------------
# last-stage-settle: the step's last stage settles the values the step ends with
# ---------------------------------------------------------------------------------------------
def _last_stage_settle(t: Target) -> None:
    s = f"fmi{t.major}"
    t.require(MODEL_C, "static void kx_invalidate(ModelInstance* m, bool keep_start);")   # settle-cache first
    # settled values contain what the derivative refresh computes: no second refresh
    t.replace(MODEL_C,
              f"static {s}Status settle_derivative_values(ModelInstance* m) {{\n"
              f"    if (refresh_derivative_values(m) != {s}OK) return {s}Error;\n",
              f"static {s}Status settle_derivative_values(ModelInstance* m) {{\n"
              f"    if (m->kx_settled) return {s}OK;   /* kaxan-build patch last-stage-settle */\n"
              f"    if (refresh_derivative_values(m) != {s}OK) return {s}Error;\n")
    signature = f"static {s}Status integrate_dopri5(ModelInstance* m, double start, double step) {{"
    t.edit_function(MODEL_C, signature, [
        # Dormand-Prince's seventh stage of the last substep is evaluated at (end, y_end), the
        # values the step ends with: settle them there, once (the settle after the loop is cached)
        ("            m->time = s >= 4 && last ? end : t + c[s] * h;\n",
         "            m->time = s >= 4 && last ? end : t + c[s] * h;\n"
         f"            if (s == 5 && last && settle_values(m) != {s}OK) {{ kx_step_failed(m, start, step, m->time, h, "
         f"STATE_LEN, attempt, \"the model equations could not be evaluated\"); return {s}Error; }}"
         "   /* last-stage-settle */\n", 1),
        ("            for (size_t i = 0; i < n; ++i) m->y[i] = y0[i];\n            m->time = t;\n",
         "            for (size_t i = 0; i < n; ++i) m->y[i] = y0[i];\n            m->time = t;\n"
         "            m->kx_settled = false;   /* the settled end was rejected (last-stage-settle) */\n", 1),
    ])


# ---------------------------------------------------------------------------------------------
# batch-record: n steps and their outputs in one call (csrc/fmi*/record.c)
# ---------------------------------------------------------------------------------------------
def _batch_record(t: Target) -> None:
    # the loop calls the exported (api-guard) fmi*DoStep and fmi*GetReal/GetFloat64
    get = "fmi2GetReal" if t.fmi == FMI2 else "fmi3GetFloat64"
    for name in (f"fmi{t.major}DoStep", get):
        t.require(MODEL_C, f"FMI_EXPORT fmi{t.major}Status {name}(")
    t.append_fragment("record.c")


# ---------------------------------------------------------------------------------------------
# dense-record: a batch's samples from the integrator's continuous extension (csrc/*/dense.c)
# ---------------------------------------------------------------------------------------------
def _copy_pairs(flat: dict):
    """(a, b) for every equation of the flat model that only copies: ``a = b`` of two variables
    (or array elements with constant indices, or whole arrays of one size: element by element)
    and ``{a1, a2, ...} = b``. Names of elements are ``name[i]``; anything else (a sign, a sum,
    a function) is not a copy."""
    variables = flat["variables"]

    def ref(node):
        v = node.get("VarRef") if isinstance(node, dict) else None
        if not isinstance(v, dict) or not isinstance(v.get("name"), dict):
            return None
        subs = v.get("subscripts") or []
        if not all(isinstance(x, dict) and "Index" in x for x in subs):
            return None
        return v["name"].get("name"), tuple(int(x["Index"]["value"]) for x in subs)

    def elements(r):
        name, subs = r
        if subs:
            return [f"{name}[{','.join(map(str, subs))}]"]
        dims = (variables.get(name) or {}).get("dims") or []
        if not dims:
            return [name]
        if len(dims) != 1:
            return None
        return [f"{name}[{i}]" for i in range(1, int(dims[0]) + 1)]

    for equation in flat.get("equations") or []:
        binary = (equation.get("residual") or {}).get("Binary") if isinstance(equation, dict) else None
        if not isinstance(binary, dict) or binary.get("op") != "Sub":
            continue
        sides = []
        for node in (binary.get("lhs"), binary.get("rhs")):
            r = ref(node)
            if r is not None:
                sides.append(elements(r))
            elif isinstance(node, dict) and isinstance(node.get("Array"), dict):
                refs = [ref(x) for x in node["Array"].get("elements") or []]
                parts = [elements(r) for r in refs] if all(refs) else None
                sides.append(None if parts is None or any(p is None or len(p) != 1 for p in parts)
                             else [p[0] for p in parts])
            else:
                sides.append(None)
        if None not in sides and len(sides[0]) == len(sides[1]):
            yield from zip(*sides)


def state_aliases(t: Target) -> list[tuple[int, int, int]]:
    """(output value reference, state value reference, element offset) for every Real output
    that is a copy of a continuous state through copy equations (``z = eta[3]`` by way of
    ``vehicle.eta = vehicle.kinematics.eta``): its value is the state's, bit for bit."""
    parent: dict[str, str] = {}
    seen: set[str] = set()

    def find(x):
        while parent.get(x, x) != x:
            x = parent[x]
        return x

    for a, b in _copy_pairs(t.flat):
        seen.update((a, b))
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
    nodes = list(t.root.iter("ScalarVariable")) if t.fmi == FMI2 else list(t.root.find("ModelVariables"))
    by_vr = {int(v.get("valueReference")): v for v in nodes}
    if t.fmi == FMI2:
        real = [v.find("Real") for v in nodes]
        states = {nodes[int(r.get("derivative")) - 1].get("name") for r in real
                  if r is not None and r.get("derivative")}
    else:
        states = {by_vr[int(v.get("derivative"))].get("name") for v in nodes if v.get("derivative")}
    vr = t.variables()

    def state_ref(name):                          # (vr, offset) of a state or a state's element
        if name in states:
            return vr[name], 0
        base, _, index = name.partition("[")
        if base in states and index[:-1].isdigit():
            return vr[base], int(index[:-1]) - 1
        return None

    by_class: dict[str, tuple[int, int]] = {}
    for name in seen:
        found = state_ref(name)
        if found is not None:
            by_class.setdefault(find(name), found)
    aliases = []
    for v in nodes:
        kind = v.find("Real") if t.fmi == FMI2 else (v if v.tag == "Float64" else None)
        if v.get("causality") != "output" or kind is None or v.get("name") not in seen:
            continue
        target = by_class.get(find(v.get("name")))
        if target is not None and state_ref(v.get("name")) is None:
            aliases.append((int(v.get("valueReference")), *target))
    return sorted(aliases)


def _dense_record(t: Target) -> None:
    s = f"fmi{t.major}"
    t.require(MODEL_C, f"FMI_EXPORT {s}Status kaxan_{s}Record(")        # batch-record first
    t.require(MODEL_C, "static void kx_invalidate(ModelInstance* m, bool keep_start);")   # settle-cache
    t.replace(MODEL_H, "    uint64_t settles;                 /* settles of the values (settle-cache) */\n",
              "    uint64_t settles;                 /* settles of the values (settle-cache) */\n"
              "    struct KxDenseSink* dense;        /* the batch an accepted substep writes samples to (dense-record) */\n")
    signature = f"static {s}Status integrate_dopri5(ModelInstance* m, double start, double step) {{"
    t.replace(MODEL_C, signature,
              "/* kaxan-build patch \"dense-record\" (csrc/common/dense.c) */\n"
              "static void kx_dense_substep(ModelInstance* m, double t, double h, double t1, const double* y0, "
              "double k[7][STATE_LEN]);\n" + signature)
    t.edit_function(MODEL_C, signature, [
        # an accepted substep, before its seventh stage becomes the next one's first
        ("        if (error <= 1.0) {\n",
         "        if (error <= 1.0) {\n"
         "            if (m->kx.dense) kx_dense_substep(m, t, h, last ? end : t + h, y0, k);   /* dense-record */\n", 1),
    ])
    # a failing chunk is stepped again sample by sample, which reports the failure: not twice
    t.replace(MODEL_C, "                           size_t worst, unsigned long attempts, const char* reason) {\n"
                       "    char where[256];\n",
              "                           size_t worst, unsigned long attempts, const char* reason) {\n"
              "    if (m->kx.dense) return;   /* kaxan-build patch dense-record: the batch is stepped again */\n"
              "    char where[256];\n")
    aliases = state_aliases(t)
    table = ", ".join(f"{{{o}u, {v}u, {k}u}}" for o, v, k in aliases) or "{0u, 0u, 0u}"
    # common: the sink, the interpolation, the state aliases, the rows. rumoca's value-reference
    # table names a state's first slot `index` (FMI 2.0, scalars) or `base` + `count` (FMI 3.0)
    t.append_fragment("dense.c", ALIASES=table, ALIAS_COUNT=str(len(aliases)),
                      REF_FIRST="ref->index" if t.fmi == FMI2 else "ref->base",
                      REF_COUNT="1" if t.fmi == FMI2 else "ref->count")
    t.append_fragment("record_dense.c")       # the version's exported function


# ---------------------------------------------------------------------------------------------
# refresh-in-place: no copy of every value before each refresh of the model
# ---------------------------------------------------------------------------------------------
def _refresh_in_place(t: Target) -> None:
    """rumoca's rmc_refresh copies the whole value array (Y_LEN doubles) before every refresh
    to put it back if the refresh fails; every model evaluation pays the copy (a tenth of the
    umbilical's). The plans are plain assignments (settle-cache checks it), so a failed refresh
    only leaves algebraic values that the next refresh computes again from the unchanged states,
    inputs and parameters; the call fails either way, and doStep puts its own copy back."""
    s = f"fmi{t.major}"
    t.require(MODEL_C, "static void kx_invalidate(ModelInstance* m, bool keep_start);")   # settle-cache first
    signature = (f"static {s}Status rmc_refresh(ModelInstance* m, const RmcStep* steps, size_t nsteps, "
                 "const size_t* complete, size_t ncomplete) {")
    t.edit_function(MODEL_C, signature, [
        ("    double incoming[Y_LEN];\n", "", 1),
        ("    memcpy(incoming, m->y, sizeof(incoming));\n",
         "    /* kaxan-build patch \"refresh-in-place\": no copy to restore (runner/build/PATCHES.md) */\n", 1),
        ("    memcpy(m->y, incoming, sizeof(incoming));\n", "", 1),
    ])


# ---------------------------------------------------------------------------------------------
# chebyshev-steps: RKC substeps for a model stiff on the real axis (csrc/common/rkc.c)
# ---------------------------------------------------------------------------------------------
def _chebyshev_steps(t: Target) -> None:
    """With integrator = "rkc" (fmus/manifest.toml): fmi*DoStep integrates with the
    Runge-Kutta-Chebyshev method; Dormand-Prince stays in the binary (kaxan_integrator)."""
    if t.integrator != "rkc":
        return
    s = f"fmi{t.major}"
    signature = f"static {s}Status integrate_dopri5(ModelInstance* m, double start, double step) {{"
    for fact in ("static unsigned long kx_substep_budget(double step);",              # substep-budget
                 "static void kx_invalidate(ModelInstance* m, bool keep_start);",     # settle-cache
                 "typedef struct KxDenseSink {"):                                      # dense-record
        t.require(MODEL_C, fact)
    found = re.findall(r"const double tol = m->tolerance > 0\.0 \? m->tolerance : ([0-9.eE+-]+);", t.text(MODEL_C))
    if len(found) != 1:
        raise t._fail(MODEL_C, f"integrate_dopri5's default tolerance found {len(found)} time(s), expected 1")
    # rho, its eigenvector and age are FMU state (plain data); which integrator runs is the instance's
    t.replace(MODEL_H, "KxEnvironment kx; } ModelInstance;",
              "double kx_rkc_rho; unsigned long kx_rkc_age; unsigned long kx_rkc_fallback; "
              "double kx_rkc_first; "
              "double kx_rkc_vector[STATE_LEN]; "
              "/* kaxan-build chebyshev-steps */\nKxEnvironment kx; } ModelInstance;")
    t.replace(MODEL_H, "    uint64_t evaluations;             /* evaluations of the derivatives */\n",
              "    uint64_t evaluations;             /* evaluations of the derivatives */\n"
              "    bool dormand_prince;              /* step with rumoca's Dormand-Prince, not RKC (kaxan_integrator) */\n")
    # fmi*Instantiate and fmi*Reset start without an estimate of the spectral radius
    t.replace(MODEL_C, "m->tolerance=0.0; m->rmc_cs_substep=0.0;",
              "m->tolerance=0.0; m->rmc_cs_substep=0.0; m->kx_rkc_rho=0.0; m->kx_rkc_age=0; m->kx_rkc_fallback=0; "
              ""
              "m->kx_rkc_first=0.0; "
              "memset(m->kx_rkc_vector, 0, sizeof m->kx_rkc_vector);")
    call = (f"    {s}Status advanced = integrate_dopri5(m, current, step);" if t.fmi == FMI2
            else f"    {s}Status advanced=integrate_dopri5(m,current,step);")
    t.replace(MODEL_C, call, f"    {s}Status advanced = kx_integrate(m, current, step);   /* chebyshev-steps */")
    t.replace(MODEL_C, signature,
              "/* kaxan-build patch \"chebyshev-steps\" (csrc/common/rkc.c) */\n"
              f"static {s}Status kx_integrate(ModelInstance* m, double start, double step);\n" + signature)
    # an importer that defines no tolerance (libcosim) gets the model's DefaultExperiment one
    # (rumoca's fixed 1e-6 asks 3x the work of the tolerance the model was tuned at)
    experiment = t.root.find("DefaultExperiment")
    default = experiment.get("tolerance") if experiment is not None else None
    t.append_fragment("rkc.c", DEFAULT_TOLERANCE=repr(float(default)) if default else found[0])


# ---------------------------------------------------------------------------------------------
# input-ramps: fmi2SetRealInputDerivatives, canInterpolateInputs (csrc/fmi2/ramps.c)
# ---------------------------------------------------------------------------------------------
def _input_ramps(t: Target) -> None:
    """With interpolate_inputs = true (fmus/manifest.toml): the first derivatives of the Real
    inputs a master sets hold over the next fmi2DoStep (inputs ramped, not held)."""
    if not t.interpolate_inputs:
        return
    s = "fmi2"
    inputs = [v for v in t.root.iter("ScalarVariable") if v.get("causality") == "input" and v.find("Real") is not None]
    if not inputs:
        raise t._fail(MODEL_C, "interpolate_inputs = true, but the model has no Real inputs")
    t.replace(MODEL_H, "KxEnvironment kx; } ModelInstance;",
              f"size_t kx_ramps; size_t kx_ramp_index[{len(inputs)}]; double kx_ramp_rate[{len(inputs)}]; "
              f"double kx_ramp_base[{len(inputs)}]; double kx_ramp_start; bool kx_ramping; "
              "/* kaxan-build input-ramps */\nKxEnvironment kx; } ModelInstance;")
    t.replace(MODEL_C, "m->tolerance=0.0; m->rmc_cs_substep=0.0;",
              "m->tolerance=0.0; m->rmc_cs_substep=0.0; m->kx_ramps=0; m->kx_ramping=false;")
    # every evaluation and settle inside a step sees the inputs at its own time
    t.replace(MODEL_C, '/* kaxan-build patch "settle-cache" (csrc/common/cache.c) */\n',
              '/* kaxan-build patch "input-ramps" (csrc/fmi2/ramps.c) */\n'
              "static void kx_ramp_inputs(ModelInstance* m);\n"
              "static void kx_ramp_begin(ModelInstance* m, double current);\n"
              "static void kx_ramp_end(ModelInstance* m, bool done);\n"
              f"static {s}Status kx_set_ramps({s}Component c, const {s}ValueReference vr[], size_t nvr, "
              f"const {s}Integer order[], const {s}Real value[]);\n"
              '/* kaxan-build patch "settle-cache" (csrc/common/cache.c) */\n')
    for head in (f"static {s}Status settle_values(ModelInstance* m) {{\n",
                 f"static {s}Status evaluate_derivatives(ModelInstance* m) {{\n"):
        t.replace(MODEL_C, head, head + "    kx_ramp_inputs(m);   /* input-ramps */\n")
    t.sub(MODEL_C, rf"^(    {s}Status advanced = \w+\(m, current, step\);.*\n)",
          r"    kx_ramp_begin(m, current);   /* input-ramps */\n\1"
          r"    kx_ramp_end(m, advanced == fmi2OK || advanced == fmi2Warning);\n")
    t.sub(MODEL_C, rf"^static {s}Status kx_rumoca_{s}SetRealInputDerivatives\(([^)]*)\) \{{.*\}}$",
          f"static {s}Status kx_rumoca_{s}SetRealInputDerivatives(\\1) {{ return kx_set_ramps(c, vr, nvr, order, value); }}")
    # a derivative changes nothing at the step's start: the derivative it starts from stays
    t.replace(MODEL_C, f"    if (kx_m) kx_invalidate(kx_m, false);   /* settle-cache */\n"
                       f"    const {s}Status kx_status = kx_rumoca_{s}SetRealInputDerivatives(",
              f"    if (kx_m) kx_invalidate(kx_m, true);   /* settle-cache; input-ramps: the start derivative stays */\n"
              f"    const {s}Status kx_status = kx_rumoca_{s}SetRealInputDerivatives(")
    t.root.find("CoSimulation").set("canInterpolateInputs", "true")
    t.append_fragment("ramps.c", RAMPS_MAX=str(len(inputs)))


@dataclass(frozen=True)
class Patch:
    """One post-processing patch: name, FMI versions, what it does, and its note for rumoca."""

    name: str
    fmi: tuple[str, ...]
    summary: str
    apply: Callable[[Target], None]


PATCHES: list[Patch] = [
    Patch("instance-environment", (FMI2, FMI3),
          "ModelInstance gets KxEnvironment: instance name, loggingOn per category, message count",
          _instance_environment),
    Patch("logging", (FMI2, FMI3),
          "messages carry the instance name and a declared category; loggingOn is honoured",
          _logging),
    Patch("init-only-parameters", (FMI2, FMI3),
          "parameters that only set start values are variability=\"fixed\", not falsely tunable",
          _init_only_parameters),
    Patch("initial-states", (FMI2, FMI3),
          "in Initialization Mode the getters see the states at their start values, not zero",
          _initial_states),
    Patch("substep-budget", (FMI2, FMI3),
          "doStep's substep budget scales with the step; failure is Error with time, step and reason",
          _substep_budget),
    Patch("api-guard", (FMI2, FMI3),
          "every exported function is wrapped; an Error without a message gets one",
          _api_guard),
    Patch("fmu-state", (FMI2, FMI3),
          "Get/Set/FreeFMUstate and (De)Serialize of the plain-data instance; capability flags",
          _fmu_state),
    Patch("settle-cache", (FMI2, FMI3),
          "values are settled once per change of the instance, not once per value reference read",
          _settle_cache),
    Patch("derivative-reuse", (FMI2, FMI3),
          "a communication step starts from the derivative the previous one ended on",
          _derivative_reuse),
    Patch("last-stage-settle", (FMI2, FMI3),
          "the last Runge-Kutta stage of a step settles the values the step ends with (no second settle)",
          _last_stage_settle),
    Patch("batch-record", (FMI2, FMI3),
          "kaxan_fmi*Record: n steps and the outputs after each in one call (a loop over doStep/get)",
          _batch_record),
    Patch("dense-record", (FMI2, FMI3),
          "kaxan_fmi*RecordDense: a batch's samples from Dormand-Prince's continuous extension, "
          "the integrator not stopped at each",
          _dense_record),
    Patch("refresh-in-place", (FMI2, FMI3),
          "a refresh of the model's values does not copy them all first (to put back on a failure)",
          _refresh_in_place),
    Patch("chebyshev-steps", (FMI2, FMI3),
          "integrator = \"rkc\": doStep's substeps by Runge-Kutta-Chebyshev, stable far out on the "
          "real axis (a model whose stiffness is damping)",
          _chebyshev_steps),
    Patch("input-ramps", (FMI2,),
          "interpolate_inputs = true: fmi2SetRealInputDerivatives, the inputs ramped over the next "
          "step (canInterpolateInputs)",
          _input_ramps),
]


def patch_names() -> list[str]:
    return [p.name for p in PATCHES]


def apply_patches(fmu_dir: Path, fmi: str, flat: dict, skip=(), integrator: str = INTEGRATORS[0],
                  interpolate_inputs: bool = False) -> list[str]:
    """Apply every patch for this FMI version to the unpacked FMU, except those named in
    ``skip``; ``integrator``, ``interpolate_inputs``: the manifest's (a patch may apply to one of them only);
    returns the names applied."""
    unknown = set(skip) - set(patch_names())
    if unknown:
        raise PatchError(f"unknown patch(es) {', '.join(sorted(unknown))} (known: {', '.join(patch_names())})")
    target = Target(fmu_dir, fmi, flat, integrator=integrator, interpolate_inputs=interpolate_inputs)
    target.fixed_parameters = []
    applied = []
    for patch in PATCHES:
        if fmi in patch.fmi and patch.name not in skip:
            target.patch = patch.name
            patch.apply(target)
            applied.append(patch.name)
    target.write()
    return applied
