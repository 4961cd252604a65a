"""Compares odocab's decoded signals (LINE, MESSAGE.SIGNAL, VALUE per line) with
cantools' decoding of the same candump log through the same DBC.

A frame cantools refuses (a remote frame's empty data, a multiplexor value the DBC
does not list) must give odocab nothing but the signals outside the multiplexing.
"""
import sys

import cantools
import cantools.logreader


def main(dbc_path, log_path, ours_path):
    db = cantools.database.load_file(dbc_path, strict=True)
    ours = {}
    for row in open(ours_path):
        line, name, value = row.rstrip("\n").split("\t")
        ours[(int(line), name)] = float(value) if "." in value or "e" in value else int(value)
    theirs = {}
    plain_only = set()
    parser = cantools.logreader.Parser()
    with open(log_path) as f:
        for number, text in enumerate(f, start=1):
            frame = parser.parse(text.rstrip("\n"))
            if frame is None:
                continue
            try:
                message = db.get_message_by_frame_id(frame.frame_id)
            except KeyError:
                continue
            try:
                decoded = message.decode(frame.data, decode_choices=False)
            except cantools.database.DecodeError:
                plain_only.add((number, message))
                continue
            for name, value in decoded.items():
                theirs[(number, f"{message.name}.{name}")] = value
    failures = []
    for key, value in theirs.items():
        if key not in ours:
            failures.append(f"line {key[0]}: {key[1]} = {value!r} from cantools, none from odocab")
        elif ours[key] != value:
            failures.append(f"line {key[0]}: {key[1]} = {ours[key]!r} from odocab, {value!r} from cantools")
    for key in ours.keys() - theirs.keys():
        number, name = key
        refused = [m for (n, m) in plain_only if n == number]
        plain = refused and any(
            f"{m.name}.{s.name}" == name and s.multiplexer_ids is None for m in refused for s in m.signals
        )
        if not plain:
            failures.append(f"line {number}: {name} = {ours[key]!r} from odocab, none from cantools")
    for f in failures:
        print(f"{log_path}: {f}")
    print(f"{log_path}: {len(theirs)} signal values compared with cantools, "
          f"{len(ours) - len(theirs)} outside a multiplexing cantools refused, {len(failures)} differ")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
