#!/usr/bin/env python3
"""The shape of the source (docs/ARCHITECTURE.md): no function over 120 lines, no source file over 700.

Usage: shape_check.py [--list N] DIR...   (exit 1 and one line per offender when the limits are broken)
       shape_check.py --self-test         (the checker on made-up sources it must pass and fail)

Functions are found by their braces: comments, string and character literals are blanked first, then
a '{' outside any function body opens one when the text before it, since the last ';', '{' or '}',
holds a parameter list and is not a class, struct, union, enum, namespace or an initialiser ('= {').
Lambdas and local classes count inside their function, as the reader sees them.
"""
import os
import re
import sys

MAX_FUNCTION = 120
MAX_FILE = 700
SOURCE = ('.cpp', '.h', '.inl')


def blank(text):
    """The text with comments and literals replaced by spaces (newlines kept, so lines still count)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            j = n if j < 0 else j
            out.append(' ' * (j - i))
            i = j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c == 'R' and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            end = text.find(')' + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c in '"\'':
            if c == "'" and i > 0 and text[i - 1].isalnum():  # a digit separator (1'000)
                out.append(' ')
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != '\n':
                j += 2 if text[j] == '\\' else 1
            j = min(j + 1, n)
            out.append(' ' * (j - i))
            i = j
        else:
            out.append(c)
            i += 1
    return ''.join(out)


def functions(path):
    """(first line, line count, name) of every function body in the file."""
    text = blank(open(path, encoding='utf-8', errors='replace').read())
    found = []
    stack = []  # per open brace: True when it is (inside) a function body
    start = 0   # where the current declaration's text starts
    body = None  # (line, name, depth) of the function being read
    line = 1
    for i, c in enumerate(text):
        if c == '\n':
            line += 1
        elif c in ';':
            if not any(stack):
                start = i + 1
        elif c == '{':
            in_function = any(stack)
            opens = False
            if not in_function:
                head = ' '.join(text[start:i].split())
                keyword = re.match(r'^(template\s*<.*>\s*)?(class|struct|union|enum|namespace|extern)\b', head)
                init = re.search(r'=\s*$', head) or (re.search(r'=', head.split('(')[0]) if '(' in head else False)
                opens = '(' in head and not keyword and not init
                if opens:
                    name = re.findall(r'([~\w:]+)\s*\(', head)
                    body = (line, name[0] if name else '?', len(stack))
            stack.append(in_function or opens)
            if not in_function:
                start = i + 1
        elif c == '}':
            if stack:
                stack.pop()
            if body and len(stack) == body[2]:
                found.append((body[0], line - body[0] + 1, body[1]))
                body = None
            if not any(stack):
                start = i + 1
    return found


def self_test():
    """Made-up sources: a function of 120 lines passes, one of 121 (with a lambda, a string holding a
    brace and a comment holding one) fails, and so does a file of 701 lines; a class and an
    initialiser list are not functions."""
    import tempfile
    body = lambda n: '\n'.join(['  x += 1;'] * (n - 2))
    ok = 'struct S {\n  int f() const { return 1; }\n};\nconst int t[] = {\n1, 2};\nint good(int x) {\n' + body(120) + '\n}\n'
    bad = ('namespace a {\nint bad(int x) {\n  auto l = [&](int y) { return y + 1; };\n  const char* s = "{";  // }\n'
           + body(119) + '\n}\n}  // namespace a\n')
    with tempfile.TemporaryDirectory() as d:
        open(os.path.join(d, 'ok.cpp'), 'w').write(ok)
        sizes = {name: count for _, count, name in functions(os.path.join(d, 'ok.cpp'))}
        assert sizes == {'f': 1, 'good': 120}, sizes
        assert main([d]) == 0
        open(os.path.join(d, 'bad.cpp'), 'w').write(bad)
        assert {name: count for _, count, name in functions(os.path.join(d, 'bad.cpp'))} == {'bad': 121}
        assert main([d]) == 1
        os.remove(os.path.join(d, 'bad.cpp'))
        open(os.path.join(d, 'long.cpp'), 'w').write('int x;\n' * 701)
        assert main([d]) == 1
    print('shape_check self-test: ok')
    return 0


def main(argv):
    if argv == ['--self-test']:
        return self_test()
    listing = 0
    if len(argv) > 1 and argv[0] == '--list':
        listing, argv = int(argv[1]), argv[2:]
    rows, problems = [], []
    for root in argv or ['src']:
        for d, _, names in os.walk(root):
            for f in sorted(names):
                if not f.endswith(SOURCE):
                    continue
                p = os.path.join(d, f)
                lines = open(p, encoding='utf-8', errors='replace').read().count('\n')
                if lines > MAX_FILE:
                    problems.append(f'{p}: {lines} lines (at most {MAX_FILE} per source file)')
                for first, count, name in functions(p):
                    rows.append((count, p, first, name))
                    if count > MAX_FUNCTION:
                        problems.append(f'{p}:{first}: {name} is {count} lines (at most {MAX_FUNCTION} per function)')
    for count, p, first, name in sorted(rows, reverse=True)[:listing]:
        print(f'{count:5d} {p}:{first} {name}')
    for msg in problems:
        print(msg, file=sys.stderr)
    return 1 if problems else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
