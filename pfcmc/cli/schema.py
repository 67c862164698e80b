"""``pfcmc schema``: print the JSON Schema of study files."""
from __future__ import annotations


def register(sub):
    p = sub.add_parser("schema", help="print the JSON Schema of study files (every field with its unit)")
    p.add_argument("--indent", type=int, default=2, help="JSON indent (default 2)")
    p.set_defaults(func=_main)


def _main(args) -> int:
    import json

    from ..study.schema import json_schema

    print(json.dumps(json_schema(), indent=args.indent))
    return 0
