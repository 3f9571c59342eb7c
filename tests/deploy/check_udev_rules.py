#!/usr/bin/env python3
"""Checks deploy/99-articula.rules where `udevadm verify` (systemd 254 and
later) is not available: the syntax udev itself would refuse or silently
misread, and what Articula needs from the rules.

Syntax, per udev(7): each rule is comma-separated KEY[{attr}]OP"value" pairs;
the key must exist, take (or not take) an {attr}, and allow the operator (a
match key written with "=" is the classic mistake: udev drops the pair and
the rule then matches far more than meant); MODE is octal; every GOTO has
its LABEL; SYMLINK names are relative to /dev.

Articula: a video4linux rule and a usb_device rule, each keyed on
ATTRS{idVendor} and ATTRS{idProduct}, giving group video / plugdev mode 0660
and the symlinks articula-camera / articula-trigger, the camera tagged for
systemd. IDs are four lower-case hex digits (sysfs spelling; "046D" never
matches) or the placeholder XXXX, which the file header must announce.

  check_udev_rules.py FILE    exit 0 when good, 1 with the problems listed
  check_udev_rules.py --self-test   the checker refuses known-bad rules
"""
import re
import sys

MATCH = {"==", "!="}
ASSIGN = {"=", "+=", "-=", ":="}
# key: (operators allowed, attr: "required" / "optional" / "none")
KEYS = {
    "ACTION": (MATCH, "none"),
    "DEVPATH": (MATCH, "none"),
    "KERNEL": (MATCH, "none"),
    "KERNELS": (MATCH, "none"),
    "SUBSYSTEM": (MATCH, "none"),
    "SUBSYSTEMS": (MATCH, "none"),
    "DRIVER": (MATCH, "none"),
    "DRIVERS": (MATCH, "none"),
    "TAGS": (MATCH, "none"),
    "RESULT": (MATCH, "none"),
    "PROGRAM": (MATCH, "none"),
    "ATTRS": (MATCH, "required"),
    "CONST": (MATCH, "required"),
    "TEST": (MATCH, "optional"),
    "ATTR": (MATCH | {"="}, "required"),
    "SYSCTL": (MATCH | {"="}, "required"),
    "ENV": (MATCH | {"=", "+=", ":="}, "required"),
    "NAME": (MATCH | {"=", ":="}, "none"),
    "SYMLINK": (MATCH | ASSIGN, "none"),
    "TAG": (MATCH | ASSIGN, "none"),
    "OWNER": ({"=", ":="}, "none"),
    "GROUP": ({"=", ":="}, "none"),
    "MODE": ({"=", ":="}, "none"),
    "SECLABEL": ({"=", "+=", ":="}, "required"),
    "RUN": (ASSIGN, "optional"),
    "IMPORT": ({"="}, "required"),
    "OPTIONS": ({"=", "+=", ":="}, "none"),
    "LABEL": ({"="}, "none"),
    "GOTO": ({"="}, "none"),
}
PAIR = re.compile(r'\s*([A-Z_]+)(?:\{([^{}"]*)\})?\s*(==|!=|\+=|-=|:=|=)\s*"((?:[^"\\]|\\.)*)"\s*')
USB_ID = re.compile(r"^[0-9a-f]{4}$")
PLACEHOLDER = "XXXX"


def rules_of(text):
    """(line number, rule text) for each rule, continuation lines joined."""
    rules, pending, start = [], "", 0
    for number, line in enumerate(text.splitlines(), 1):
        if not pending:
            start = number
            if not line.strip() or line.lstrip().startswith("#"):
                continue
        if line.endswith("\\"):
            pending += line[:-1]
            continue
        rules.append((start, pending + line))
        pending = ""
    if pending:
        rules.append((start, pending))
    return rules


def parse(rule):
    """[(key, attr, op, value)], or raises ValueError naming the bad part."""
    pairs, position = [], 0
    while position < len(rule):
        m = PAIR.match(rule, position)
        if not m:
            raise ValueError('not KEY{attr}OP"value" at: ' + rule[position:position + 40].strip())
        pairs.append(m.groups())
        position = m.end()
        if position < len(rule):
            if rule[position] != ",":
                raise ValueError("expected a comma at: " + rule[position:position + 40].strip())
            position += 1
            if not rule[position:].strip():
                raise ValueError("a comma ends the rule")
    return pairs


def syntax_problems(text):
    problems, labels, gotos, parsed = [], set(), [], []
    for number, rule in rules_of(text):
        try:
            pairs = parse(rule)
        except ValueError as e:
            problems.append(f"line {number}: {e}")
            continue
        parsed.append((number, pairs))
        for key, attr, op, value in pairs:
            where = f"line {number}: {key}"
            if key not in KEYS:
                problems.append(f"{where}: unknown key")
                continue
            ops, attr_rule = KEYS[key]
            if op not in ops:
                problems.append(f"{where}: operator {op} not allowed (use one of {' '.join(sorted(ops))})")
            if attr_rule == "required" and not attr:
                problems.append(f"{where}: needs {{attribute}}")
            if attr_rule == "none" and attr is not None:
                problems.append(f"{where}: takes no {{attribute}}")
            if key == "MODE" and not re.fullmatch(r"0?[0-7]{3,4}", value):
                problems.append(f'{where}: "{value}" is not an octal mode')
            if key == "SYMLINK" and op != "==" and op != "!=" and (value.startswith("/") or not value):
                problems.append(f'{where}: "{value}" must be a name relative to /dev')
            if key == "LABEL":
                labels.add(value)
            if key == "GOTO":
                gotos.append((number, value))
    for number, label in gotos:
        if label not in labels:
            problems.append(f'line {number}: GOTO "{label}" has no LABEL')
    return problems, parsed


def find(pairs, key, op, value=None, attr=None):
    return any(k == key and o == op and (value is None or v == value) and (attr is None or a == attr)
               for k, a, o, v in pairs)


def articula_problems(text, parsed):
    problems = []
    wanted = [
        ("camera", [("SUBSYSTEM", "==", "video4linux", None)],
         [("GROUP", "=", "video"), ("MODE", "=", "0660"), ("SYMLINK", "+=", "articula-camera"),
          ("TAG", "+=", "systemd")]),
        ("trigger", [("SUBSYSTEM", "==", "usb", None), ("ENV", "==", "usb_device", "DEVTYPE")],
         [("GROUP", "=", "plugdev"), ("MODE", "=", "0660"), ("SYMLINK", "+=", "articula-trigger")]),
    ]
    placeholders = 0
    for device, selectors, assignments in wanted:
        rules = [(n, p) for n, p in parsed if all(find(p, k, o, v, a) for k, o, v, a in selectors)]
        if len(rules) != 1:
            problems.append(f"{device}: {len(rules)} rules match {selectors}, expected 1")
            continue
        number, pairs = rules[0]
        for key, op, value in assignments:
            if not find(pairs, key, op, value):
                problems.append(f'line {number} ({device}): no {key}{op}"{value}"')
        for attr in ("idVendor", "idProduct"):
            ids = [v for k, a, o, v in pairs if k == "ATTRS" and a == attr and o == "=="]
            if len(ids) != 1:
                problems.append(f"line {number} ({device}): expected one ATTRS{{{attr}}}==")
            elif ids[0] == PLACEHOLDER:
                placeholders += 1
            elif not USB_ID.match(ids[0]):
                problems.append(f'line {number} ({device}): ATTRS{{{attr}}}=="{ids[0]}" is not four lower-case '
                                "hex digits, so it can never match")
    header = "\n".join(line for line in text.splitlines()[:20] if line.startswith("#"))
    if placeholders and "PLACEHOLDER" not in header:
        problems.append(f"{placeholders} IDs are the placeholder {PLACEHOLDER} but the header does not say so")
    return problems, placeholders


def check(text):
    problems, parsed = syntax_problems(text)
    if problems:
        return problems, 0
    return articula_problems(text, parsed)


GOOD = '''# PLACEHOLDER IDs
SUBSYSTEM=="video4linux", ATTRS{idVendor}=="046d", ATTRS{idProduct}=="XXXX", GROUP="video", MODE="0660", \\
  SYMLINK+="articula-camera", TAG+="systemd"
SUBSYSTEM=="usb", ENV{DEVTYPE}=="usb_device", ATTRS{idVendor}=="XXXX", ATTRS{idProduct}=="XXXX", \\
  GROUP="plugdev", MODE="0660", SYMLINK+="articula-trigger"
'''
BAD = {
    "match key assigned": ('SUBSYSTEM=="video4linux"', 'SUBSYSTEM="video4linux"'),
    "unknown key": ('GROUP="video"', 'GRUOP="video"'),
    "unquoted value": ('MODE="0660", \\\n  SYMLINK+="articula-camera"', 'MODE=0660, \\\n  SYMLINK+="articula-camera"'),
    "ATTRS without attribute": ('ATTRS{idVendor}=="046d"', 'ATTRS=="046d"'),
    "missing comma": ('GROUP="plugdev", MODE', 'GROUP="plugdev" MODE'),
    "trailing comma": ('SYMLINK+="articula-trigger"', 'SYMLINK+="articula-trigger",'),
    "mode not octal": ('MODE="0660", \\\n  SYMLINK+="articula-camera"', 'MODE="0669", \\\n  SYMLINK+="articula-camera"'),
    "absolute symlink": ('SYMLINK+="articula-trigger"', 'SYMLINK+="/dev/articula-trigger"'),
    "upper-case ID": ('=="046d"', '=="046D"'),
    "no systemd tag": (', TAG+="systemd"', ""),
    "wrong group": ('GROUP="plugdev"', 'GROUP="users"'),
    "placeholder unannounced": ("# PLACEHOLDER IDs", "# IDs"),
    "GOTO without LABEL": ("# PLACEHOLDER IDs", '# PLACEHOLDER IDs\nACTION=="remove", GOTO="nowhere"'),
}


def self_test():
    failures = []
    problems, _ = check(GOOD)
    if problems:
        failures.append("good rules refused: " + "; ".join(problems))
    for name, (old, new) in BAD.items():
        assert old in GOOD, name
        problems, _ = check(GOOD.replace(old, new, 1))
        if not problems:
            failures.append(f"not refused: {name}")
    for f in failures:
        print("check_udev_rules self-test: " + f)
    if not failures:
        print(f"check_udev_rules self-test: good rules pass, all {len(BAD)} kinds of bad rules refused")
    return 1 if failures else 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) != 2:
        print(__doc__)
        return 2
    with open(argv[1], encoding="utf-8") as f:
        text = f.read()
    problems, placeholders = check(text)
    for p in problems:
        print(f"{argv[1]}: {p}")
    if problems:
        return 1
    note = f"; {placeholders} IDs still the placeholder {PLACEHOLDER} (edit before use)" if placeholders else ""
    print(f"{argv[1]}: {len(rules_of(text))} rules, syntax and Articula's devices as expected{note}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
