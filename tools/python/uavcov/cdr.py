"""The fleet's samples in plain Python: the types of idl/uavcov.idl, read from the IDL text
itself, and their CDR as it crosses the wire (docs/python.md, "An agent over the bus").

    types = cdr.Types.from_file()            # the IDL installed beside the package
    join = types.decode("uavcov::msg::Join", data)   # bytes -> dict
    data = types.encode("uavcov::msg::GammaDecision", {...})

The encoding is plain CDR (XCDR version 1, the OMG's "CDR_LE"/"CDR_BE" encapsulations), which
Fast DDS 2.9 writes for the fleet's types: a 4-byte encapsulation header, then every member
in order, each primitive aligned to its own size (from the first byte after the header);
enums as 32-bit numbers; a string as its length with the terminating NUL, its bytes and the
NUL; a sequence as its length, then its elements; an array as its elements. Bounds are the
IDL's: a sample beyond one, a short buffer or an enum value that is no name is refused with
CdrError naming the type and the field. Only the IDL this project writes is read (modules,
enums, structs of primitives, strings, sequences, arrays and structs): anything else is
refused with its line.
"""
import os
import re
import struct

__all__ = ["CdrError", "Types"]


class CdrError(ValueError):
    """A sample that does not decode as its type, or a value that does not encode."""


_PRIMS = {
    "octet": ("B", 1), "boolean": ("?", 1), "char": ("c", 1),
    "short": ("h", 2), "unsigned short": ("H", 2),
    "long": ("i", 4), "unsigned long": ("I", 4),
    "long long": ("q", 8), "unsigned long long": ("Q", 8),
    "float": ("f", 4), "double": ("d", 8),
}
_TOKEN = re.compile(r"\s*(?:(//[^\n]*|/\*.*?\*/)|([A-Za-z_][A-Za-z0-9_]*(?:::[A-Za-z_][A-Za-z0-9_]*)*)|(\d+)|(\S))", re.S)
_UNBOUNDED = 2**32 - 1


class _Parser:
    def __init__(self, text, where):
        self.tokens = []  # (kind, value, line)
        pos = 0
        while True:
            m = _TOKEN.match(text, pos)
            if not m:
                break
            line = text.count("\n", 0, m.start(m.lastindex)) + 1
            if m.group(2):
                self.tokens.append(("id", m.group(2), line))
            elif m.group(3):
                self.tokens.append(("num", int(m.group(3)), line))
            elif m.group(4):
                self.tokens.append(("punct", m.group(4), line))
            pos = m.end(0)
        self.k = 0
        self.where = where
        self.types = {}  # scoped name -> ("struct", [(member, type)]) | ("enum", [names])

    def peek(self):
        return self.tokens[self.k] if self.k < len(self.tokens) else ("eof", None, -1)

    def next(self):
        t = self.peek()
        self.k += 1
        return t

    def fail(self, what):
        t = self.peek()
        raise CdrError(f"{self.where}:{t[2]}: {what} (at '{t[1]}'); cdr.py reads modules, enums and structs only")

    def expect(self, value):
        t = self.next()
        if t[1] != value:
            self.k -= 1
            self.fail(f"expected '{value}'")

    def parse(self):
        self.definitions([])
        if self.peek()[0] != "eof":
            self.fail("unexpected")
        return self.types

    def definitions(self, scope):
        while self.peek()[0] != "eof" and self.peek()[1] != "}":
            kind = self.next()[1]
            name = self.next()[1]
            if kind == "module":
                self.expect("{")
                self.definitions(scope + [name])
                self.expect("}")
            elif kind == "enum":
                self.expect("{")
                names = []
                while True:
                    names.append(self.next()[1])
                    if self.peek()[1] == ",":
                        self.next()
                        continue
                    break
                self.expect("}")
                self.types["::".join(scope + [name])] = ("enum", names)
            elif kind == "struct":
                self.expect("{")
                members = []
                while self.peek()[1] != "}":
                    t = self.typespec(scope)
                    member = self.next()[1]
                    while self.peek()[1] == "[":
                        self.next()
                        n = self.next()
                        if n[0] != "num":
                            self.k -= 1
                            self.fail("an array's length must be a number")
                        self.expect("]")
                        t = ("array", t, n[1])
                    self.expect(";")
                    members.append((member, t))
                self.expect("}")
                self.types["::".join(scope + [name])] = ("struct", members)
            else:
                self.k -= 2
                self.fail(f"'{kind}' is not read")
            self.expect(";")

    def typespec(self, scope):
        words = [self.next()[1]]
        while words[-1] in ("unsigned", "long") and self.peek()[1] in ("long", "short"):
            words.append(self.next()[1])
        name = " ".join(words)
        if name in _PRIMS:
            return ("prim",) + _PRIMS[name]
        if name == "string":
            return ("string", self.bound())
        if name == "sequence":
            self.expect("<")
            elem = self.typespec(scope)
            bound = _UNBOUNDED
            if self.peek()[1] == ",":
                self.next()
                bound = self.next()[1]
            self.expect(">")
            return ("seq", elem, bound)
        # A struct or enum, by its name as written: resolved from the innermost scope out.
        for k in range(len(scope), -1, -1):
            full = "::".join(scope[:k] + [name])
            if full in self.types:
                return ("named", full)
        self.k -= 1
        self.fail(f"type '{name}' is not defined before it is used")

    def bound(self):
        if self.peek()[1] != "<":
            return _UNBOUNDED
        self.next()
        n = self.next()[1]
        self.expect(">")
        return n


class _Reader:
    def __init__(self, data, what):
        if len(data) < 4:
            raise CdrError(f"{what}: {len(data)} bytes, shorter than the encapsulation header")
        kind = data[1] | (data[0] << 8)
        if kind not in (0, 1):
            raise CdrError(f"{what}: encapsulation 0x{kind:04x} is not plain CDR (0x0000 big-endian, 0x0001 little-endian)")
        self.end = "<" if kind == 1 else ">"
        self.data = data
        self.pos = 4
        self.what = what

    def align(self, n):
        off = self.pos - 4
        self.pos += (-off) % n

    def prims(self, fmt, size, count, field):
        self.align(size)
        need = size * count
        if self.pos + need > len(self.data):
            raise CdrError(f"{self.what}: {field}: the sample ends {self.pos + need - len(self.data)} bytes short")
        v = struct.unpack_from(f"{self.end}{count}{fmt}", self.data, self.pos)
        self.pos += need
        return v


class _Writer:
    def __init__(self):
        self.parts = [b"\x00\x01\x00\x00"]
        self.size = 0

    def align(self, n):
        pad = (-self.size) % n
        if pad:
            self.parts.append(b"\x00" * pad)
            self.size += pad

    def prims(self, fmt, size, values):
        self.align(size)
        b = struct.pack(f"<{len(values)}{fmt}", *values)
        self.parts.append(b)
        self.size += len(b)


class Types:
    """The structs and enums of an IDL text, by scoped name ("uavcov::msg::Join")."""

    def __init__(self, text, where="<idl>"):
        self.types = _Parser(text, where).parse()

    @classmethod
    def from_file(cls, path=None):
        path = path or os.path.join(os.path.dirname(os.path.abspath(__file__)), "uavcov.idl")
        with open(path, encoding="utf-8") as f:
            return cls(f.read(), path)

    def enum(self, name):
        """The names of an enum, in value order."""
        kind, names = self.types[name]
        if kind != "enum":
            raise KeyError(f"{name} is not an enum")
        return names

    def value(self, enum, name):
        return self.enum(enum).index(name)

    def members(self, name):
        kind, members = self.types[name]
        if kind != "struct":
            raise KeyError(f"{name} is not a struct")
        return members

    # --- decoding -------------------------------------------------------------------------
    def decode(self, name, data):
        """A sample's bytes (encapsulation first) as a dict of its members."""
        if name not in self.types:
            raise CdrError(f"{name} is not a type of the IDL")
        r = _Reader(bytes(data), name)
        return self._read(r, ("named", name), "")

    def _read(self, r, t, field):
        kind = t[0]
        if kind == "prim":
            v = r.prims(t[1], t[2], 1, field)[0]
            return v.decode("latin-1") if t[1] == "c" else v
        if kind == "string":
            n = r.prims("I", 4, 1, field)[0]
            if n == 0 or n - 1 > t[1]:
                raise CdrError(f"{r.what}: {field}: a string of {n} bytes with its NUL, bound {t[1]}")
            if r.pos + n > len(r.data):
                raise CdrError(f"{r.what}: {field}: the sample ends inside a string")
            s = r.data[r.pos:r.pos + n - 1]
            r.pos += n
            try:
                return s.decode("utf-8")
            except UnicodeDecodeError as e:
                raise CdrError(f"{r.what}: {field}: not UTF-8 ({e})") from None
        if kind in ("seq", "array"):
            if kind == "seq":
                n = r.prims("I", 4, 1, field)[0]
                if n > t[2]:
                    raise CdrError(f"{r.what}: {field}: {n} elements, bound {t[2]}")
            else:
                n = t[2]
            elem = t[1]
            if elem[0] == "prim" and elem[1] != "c":
                if n * elem[2] > len(r.data):
                    raise CdrError(f"{r.what}: {field}: {n} elements, more than the sample holds")
                if elem[1] == "B":  # octets as bytes
                    r.align(1)
                    if r.pos + n > len(r.data):
                        raise CdrError(f"{r.what}: {field}: the sample ends {r.pos + n - len(r.data)} bytes short")
                    v = r.data[r.pos:r.pos + n]
                    r.pos += n
                    return v
                return list(r.prims(elem[1], elem[2], n, field)) if n else []
            return [self._read(r, elem, f"{field}[{k}]") for k in range(n)]
        # named
        kind2, body = self.types[t[1]]
        if kind2 == "enum":
            v = r.prims("I", 4, 1, field)[0]
            if v >= len(body):
                raise CdrError(f"{r.what}: {field}: {v} is not a value of {t[1]} ({', '.join(body)})")
            return v
        return {m: self._read(r, mt, f"{field}.{m}" if field else m) for m, mt in body}

    # --- encoding -------------------------------------------------------------------------
    def encode(self, name, value):
        """A dict of the type's members as a sample's bytes (little-endian CDR)."""
        if name not in self.types:
            raise CdrError(f"{name} is not a type of the IDL")
        w = _Writer()
        self._write(w, ("named", name), value, "")
        return b"".join(w.parts)

    def _write(self, w, t, v, field):
        kind = t[0]
        try:
            if kind == "prim":
                if t[1] == "c":
                    v = v.encode("latin-1")
                w.prims(t[1], t[2], [v])
                return
            if kind == "string":
                b = v.encode("utf-8")
                if len(b) > t[1]:
                    raise CdrError(f"{field}: a string of {len(b)} bytes, bound {t[1]}")
                w.prims("I", 4, [len(b) + 1])
                w.parts.append(b + b"\x00")
                w.size += len(b) + 1
                return
        except struct.error as e:
            raise CdrError(f"{field}: {v!r} does not encode as {t}: {e}") from None
        if kind in ("seq", "array"):
            n = len(v)
            if kind == "seq":
                if n > t[2]:
                    raise CdrError(f"{field}: {n} elements, bound {t[2]}")
                w.prims("I", 4, [n])
            elif n != t[2]:
                raise CdrError(f"{field}: {n} elements, the array has {t[2]}")
            elem = t[1]
            if elem[0] == "prim" and elem[1] != "c":
                if n:
                    try:
                        w.prims(elem[1], elem[2], bytes(v) if elem[1] == "B" else [x for x in v])
                    except struct.error as e:
                        raise CdrError(f"{field}: does not encode as {elem}: {e}") from None
                return
            for k, x in enumerate(v):
                self._write(w, elem, x, f"{field}[{k}]")
            return
        kind2, body = self.types[t[1]]
        if kind2 == "enum":
            if isinstance(v, str):
                v = body.index(v)
            if not 0 <= v < len(body):
                raise CdrError(f"{field}: {v} is not a value of {t[1]}")
            w.prims("I", 4, [v])
            return
        for m, mt in body:
            if m not in v:
                raise CdrError(f"{field}: member '{m}' is missing")
            self._write(w, mt, v[m], f"{field}.{m}" if field else m)
