"""``quadsitl key new FILE``: a MAVLink 2 signing key for ``quadsitl up --signing-key FILE``.

The file holds the 32-byte secret as 64 hex characters and is created with mode 0600 (an
existing file is never overwritten). ``--passphrase P`` derives the key as SHA-256(P), the
derivation MAVProxy's ``signing key P`` uses, so MAVProxy can sign with the same key.
"""

from __future__ import annotations

import argparse


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("key", help="create a MAVLink 2 signing key file", description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="key_command", required=True, metavar="ACTION")
    q = sub.add_parser("new", help="create a new key file (mode 0600)")
    q.add_argument("file")
    q.add_argument("--passphrase", default=None,
                   help="derive the key as SHA-256 of this passphrase (MAVProxy's 'signing key'); default random")
    p.set_defaults(func=run)


def run(args) -> int:
    import hashlib
    import sys

    from quadsitl.link.signing import new_key_file, write_key

    try:
        if args.passphrase is None:
            new_key_file(args.file)
        else:
            if not args.passphrase:
                print("error: an empty passphrase is no secret", file=sys.stderr)
                return 2
            write_key(args.file, hashlib.sha256(args.passphrase.encode("utf-8")).digest(), exclusive=True)
    except FileExistsError:
        print(f"error: {args.file} exists; not overwriting a key", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"error: {args.file}: {exc}", file=sys.stderr)
        return 1
    print(f"wrote a signing key to {args.file} (mode 0600)")
    return 0
