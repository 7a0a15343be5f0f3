#!/usr/bin/env python3
"""Generates fields.tsv: every numeric field of a case (src/case.rs) at 0, negative, NaN, inf,
1e308 and a wrong type (a string), through `--set`, on `run` (a short run) and, for NaN and
1e308, on `show`. Run from this directory: `python3 gen_fields.py > fields.tsv`.

What each field accepts (the expected exit code) is a physical judgement written below, not
the program's behaviour: a value the fixed program must refuse exits 2 naming the field and
the value; a value that is legitimately allowed (0 for a mass that may be absent, a negative
aerodynamic constant, ...) exits 0.
"""

# (case, dotted path, kind, zero_ok, negative_ok, extra --set words before the value)
EN = "en50318"
ZZ = "zhou-zhang-2011"
BM = "benchmark-55m"
HHT = '--set integration.scheme="hht"'
FIELDS = [
    (EN, "line.spans", "int", False, False, ""),
    (EN, "line.span_length_m", "float", False, False, ""),
    (EN, "line.encumbrance_m", "float", False, False, ""),
    (EN, "line.contact_wire_height_m", "float", False, False, ""),
    (EN, "line.element_length_m", "float", False, False, ""),
    (EN, "line.dropper_positions_m[0]", "float", False, False, ""),
    (EN, "line.dropper_positions_m[8]", "float", False, False, ""),
    (BM, "line.presag_m[0]", "float", True, False, ""),
]
for w in ["contact_wire", "messenger_wire"]:
    for f in ["linear_density_kg_per_m", "bending_stiffness_nm2", "tension_n",
              "cross_section_m2", "strand_diameter_m"]:
        FIELDS.append((EN, f"{w}.{f}", "float", False, False, ""))
S25 = "system25"
for f in ["length_m", "tension_n", "linear_density_kg_per_m", "bending_stiffness_nm2",
          "cross_section_m2"]:
    FIELDS.append((S25, f"stitch_wire.{f}", "float", False, False, ""))
# a support index: 0 is an anchor (no stitch wire there); -1 is no index
FIELDS.append((S25, "stitch_wire.supports[0]", "int", False, False, ""))
FIELDS += [
    (EN, "droppers.stiffness_n_per_m", "float", False, False, ""),
    (EN, "droppers.linear_density_kg_per_m", "float", True, False, ""),
    (EN, "droppers.messenger_clamp_mass_kg", "float", True, False, ""),
    (EN, "droppers.contact_clamp_mass_kg", "float", True, False, ""),
    (EN, "supports.messenger_stiffness_n_per_m", "float", False, False, ""),
    (EN, "supports.messenger_mass_kg", "float", True, False, ""),
    (EN, "supports.steady_arm_stiffness_n_per_m", "float", False, False, ""),
    (EN, "supports.steady_arm_mass_kg", "float", True, False, ""),
    (EN, "damping.alpha_per_s", "float", True, False, ""),
    (EN, "damping.beta_s", "float", True, False, ""),
    (ZZ, "damping.coefficient_ns_per_m2", "float", True, False, ""),
    (ZZ, "damping.beta_s", "float", True, False, ""),
    (EN, "pantograph[0].offset_m", "float", True, False, ""),
    (EN, "pantograph[0].static_force_n", "float", False, False, ""),
]
for s, last in [(0, False), (1, True)]:
    FIELDS += [
        (EN, f"pantograph[0].stages[{s}].mass_kg", "float", False, False, ""),
        # the last stage's spring to the car body may be absent (0), the others may not
        (EN, f"pantograph[0].stages[{s}].stiffness_n_per_m", "float", last, False, ""),
        (EN, f"pantograph[0].stages[{s}].damping_ns_per_m", "float", True, False, ""),
    ]
FIELDS += [
    (ZZ, "pantograph[0].stages[2].mass_kg", "float", False, False, ""),
    (ZZ, "pantograph[0].stages[2].stiffness_n_per_m", "float", True, False, ""),
    (ZZ, "pantograph[0].stages[2].damping_ns_per_m", "float", True, False, ""),
    (ZZ, "pantograph[0].aerodynamic.stage", "int", False, False, ""),
    # a·v² + b·v + c: a, b, c may be 0; a negative c (a small downforce at rest) is real
    (ZZ, "pantograph[0].aerodynamic.a", "float", True, False, ""),
    (ZZ, "pantograph[0].aerodynamic.b", "float", True, False, ""),
    (ZZ, "pantograph[0].aerodynamic.c", "float", True, True, ""),
    (EN, "contact.stiffness_n_per_m", "float", False, False, ""),
    (EN, "integration.dt_s", "float", False, False, ""),
    (EN, "integration.newmark_beta", "float", False, False, ""),
    (EN, "integration.newmark_gamma", "float", False, False, ""),
    (EN, "integration.hht_alpha", "float", True, False, HHT),
    (EN, "run.speed_kmh", "float", False, False, ""),
    (EN, "run.start_m", "float", True, False, ""),
    (EN, "run.filter_cutoff_hz", "float", False, False, ""),
]

# Where the general rule does not fit: (path, label) -> (exit, field, value).
# A negative a or b makes the whole uplift law negative at the run speed: the message may
# blame the law (pantograph[0].aerodynamic) rather than one coefficient, and give the sum.
OVERRIDES = {
    ("pantograph[0].aerodynamic.a", "neg"): (2, "pantograph[0].aerodynamic", "-"),
    ("pantograph[0].aerodynamic.b", "neg"): (2, "pantograph[0].aerodynamic", "-"),
}

SHORT = "--no-save -q --set run.end_m=12.0 --set run.analysis_window_m=[2.0,12.0]"
# (label, TOML text, what stderr must show)
VALUES = [("zero", "0", "0"), ("neg", "-1", "-1"), ("nan", "nan", "nan"),
          ("inf", "inf", "inf"), ("huge", "1e308", "1e308"), ("string", "abc", "abc")]


def slug(case, path):
    s = path.replace("[", "").replace("]", "").replace(".", "-")
    return s if case == EN else f"{ {ZZ: 'zz', BM: 'bm', S25: 's25'}[case]}-{s}"


def case_arg(case):
    # the case is copied to case.toml in the entry's directory
    return "case.toml", f"case:{case}"


print("# Generated by gen_fields.py: every numeric case field at 0, negative, NaN, inf, 1e308")
print("# and a string. Format: see README.md. Do not edit by hand; edit the generator.")
for case, path, kind, zero_ok, neg_ok, extra in FIELDS:
    arg, opt = case_arg(case)
    for label, text, shown in VALUES:
        ok = (label == "zero" and zero_ok) or (label == "neg" and neg_ok)
        if kind == "int" and label == "neg":
            ok = False
        pre = f"{extra} " if extra else ""
        words = f"run {arg} {SHORT} {pre}--set {path}={text}"
        if (path, label) in OVERRIDES:
            code, field, value = OVERRIDES[(path, label)]
            print(f"field-{slug(case, path)}-{label}\t{code}\t{words}\t{field}\t{value}\t{opt}")
        elif ok:
            print(f"field-{slug(case, path)}-{label}\t0\t{words}\t-\t-\t{opt}")
        else:
            print(f"field-{slug(case, path)}-{label}\t2\t{words}\t{path}\t{shown}\t{opt}")
        if label in ("nan", "huge"):
            words = f"show {arg} {pre}--set {path}={text}"
            print(f"show-{slug(case, path)}-{label}\t2\t{words}\t{path}\t{shown}\t{opt}")
# integer fields given a fraction, and counts out of range
print(f"field-line-spans-fraction\t2\trun case.toml {SHORT} --set line.spans=1.5\tline.spans\t1.5\tcase:{EN}")
print(f"field-line-spans-201\t2\trun case.toml {SHORT} --set line.spans=201\tline.spans\t201\tcase:{EN}")
print(f"field-aerodynamic-stage-4\t2\trun case.toml {SHORT} --set pantograph[0].aerodynamic.stage=4\tpantograph[0].aerodynamic.stage\t4\tcase:{ZZ}")
