#!/usr/bin/env python3
"""Build the book as a site that mirrors the repository, and check every link in its HTML.

    python3 scripts/book.py              # build target/site/, then check its links (exit 1 if any is broken)
    python3 scripts/book.py --out DIR    # build elsewhere

The book's pages link to the results beside them (`../results/table3/README.md`), to figures, and
to the scripts and study files that made them, with paths relative to the repository, so that
they work on GitHub. A book of `docs/` alone would break them: its HTML has no results. So the
site mirrors the repository: `docs/` is built by mdBook into `SITE/docs/`, every Markdown file of
`results/` into `SITE/results/` by a second mdBook book (its SUMMARY generated here), and every
other file a page links to or shows (a figure, a CSV, a script) is copied to its own path. A
relative link that works on GitHub then works in the site, mdBook's `.md` to `.html` aside, which
both books apply alike. Open `SITE/docs/index.html`.

The check reads every HTML file of the site and fails, naming the page, on a relative `href` or
`src` whose file is missing or whose `#anchor` names no element of that page. Standard library
only; mdBook is the one the README pins (`cargo install --locked mdbook --version 0.4.52`).
"""
from __future__ import annotations

import argparse
import html
import html.parser
import pathlib
import shutil
import subprocess
import sys
import tempfile
import urllib.parse

ROOT = pathlib.Path(__file__).resolve().parents[1]


class Links(html.parser.HTMLParser):
    """A page's relative links and images, and the ids its anchors may name."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.links: list[str] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key):
                self.ids.add(a[key])
        for key in ("href", "src"):
            v = a.get(key)
            # Relative links only: a scheme (https:, mailto:) or a root path is the web's.
            if v and not urllib.parse.urlparse(v).scheme and not v.startswith("/"):
                self.links.append(v)


def parse(page: pathlib.Path) -> Links:
    p = Links()
    p.feed(page.read_text(errors="replace"))
    return p


def results_book(src: pathlib.Path, out: pathlib.Path) -> None:
    """The second book: every Markdown file of results/, README first in each folder."""
    pages = sorted(ROOT.glob("results/**/*.md"), key=lambda p: (p.parent.as_posix(), p.name != "README.md", p.name))
    for p in pages:
        rel = p.relative_to(ROOT / "results")
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(p, src / rel)
    summary = ["# Summary", ""]
    for p in pages:
        rel = p.relative_to(ROOT / "results").as_posix()
        depth = len(pathlib.PurePosixPath(rel).parts) - (2 if p.name == "README.md" else 1)
        title = rel[:-len("/README.md")] if p.name == "README.md" else rel
        summary.append(f"{'  ' * max(depth, 0)}- [{title or 'results'}]({rel})")
    (src / "SUMMARY.md").write_text("\n".join(summary) + "\n")
    # Without the default preprocessors a README stays README.html, the name the docs' links
    # (README.md, made .html) give it; its pages are named by their paths, as on GitHub.
    (src.parent / "book.toml").write_text(
        '[book]\ntitle = "ftql results"\nsrc = "src"\n\n[build]\nuse-default-preprocessors = false\n'
        'create-missing = false\n\n[output.html]\n[output.html.print]\nenable = false\n')
    subprocess.run(["mdbook", "build", str(src.parent), "--dest-dir", str(out)], check=True)


def copy_linked(site: pathlib.Path) -> int:
    """Copies every file a page links to that the site lacks and the repository has, at its own
    path; the number copied."""
    copied = 0
    for page in site.rglob("*.html"):
        for link in parse(page).links:
            path = urllib.parse.unquote(link.split("#")[0].split("?")[0])
            if not path:
                continue
            target = (page.parent / path).resolve()
            try:
                rel = target.relative_to(site.resolve())
            except ValueError:
                continue
            source = ROOT / rel
            if not target.exists() and source.is_file():
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy(source, target)
                copied += 1
            elif source.is_dir() and not (target / "index.html").exists():
                copied += folder_page(source, target)
    return copied


# A file of a linked folder larger than this is listed but not copied into the site.
MAX_COPY = 1 << 20


def folder_page(source: pathlib.Path, target: pathlib.Path) -> int:
    """A linked folder (GitHub shows its listing): an index.html listing the files git tracks in
    it, each copied beside it but those over MAX_COPY; the number copied."""
    files = subprocess.run(["git", "ls-files", "--", str(source.relative_to(ROOT))], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.split()
    target.mkdir(parents=True, exist_ok=True)
    items, copied = [], 0
    for f in files:
        rel = pathlib.Path(f).relative_to(source.relative_to(ROOT))
        size = (ROOT / f).stat().st_size
        name = html.escape(rel.as_posix())
        page = (target / rel).with_suffix(".html")
        if rel.suffix == ".md" and page.exists():
            # A Markdown file is a page of the site already.
            items.append(f'<li><a href="{urllib.parse.quote(page.relative_to(target).as_posix())}">{name}</a></li>')
        elif size <= MAX_COPY:
            (target / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(ROOT / f, target / rel)
            copied += 1
            items.append(f'<li><a href="{urllib.parse.quote(rel.as_posix())}">{name}</a></li>')
        else:
            items.append(f"<li>{name} ({size / 1e6:.1f} MB: in the repository, not in the site)</li>")
    title = html.escape(source.relative_to(ROOT).as_posix() + "/")
    (target / "index.html").write_text(
        f"<!doctype html><meta charset=utf-8><title>{title}</title><h1>{title}</h1><ul>{''.join(items)}</ul>\n")
    return copied


def broken(site: pathlib.Path) -> list[str]:
    """Every relative link of the site's pages whose file or anchor is missing."""
    out, ids = [], {}
    for page in sorted(site.rglob("*.html")):
        if "/results/" not in page.as_posix() and "/docs/" not in page.as_posix():
            continue
        links = parse(page)
        ids[page.resolve()] = links.ids
        for link in links.links:
            path, _, anchor = link.partition("#")
            path = urllib.parse.unquote(path.split("?")[0])
            target = (page.parent / path).resolve() if path else page.resolve()
            name = page.relative_to(site)
            if target.is_dir():
                # A web server shows a folder by its index.html.
                target = target / "index.html"
            if not target.exists():
                out.append(f"{name}: {link}: no file {target.relative_to(site.resolve()) if site.resolve() in target.parents else target}")
            elif anchor and target.suffix == ".html":
                if target not in ids:
                    ids[target] = parse(target).ids
                if urllib.parse.unquote(anchor) not in ids[target]:
                    out.append(f"{name}: {link}: no #{anchor} in {target.name}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "target" / "site"), help="the site's folder (default target/site)")
    a = ap.parse_args()
    site = pathlib.Path(a.out)
    if shutil.which("mdbook") is None:
        print("mdbook is not installed: cargo install --locked mdbook --version 0.4.52", file=sys.stderr)
        return 2
    shutil.rmtree(site, ignore_errors=True)
    subprocess.run(["mdbook", "build", str(ROOT / "docs"), "--dest-dir", str(site / "docs")], check=True)
    with tempfile.TemporaryDirectory() as tmp:
        results_book(pathlib.Path(tmp) / "src", site / "results")
    # A link to a folder shows its README on GitHub: the folder's README page is its index here.
    for readme in (site / "results").rglob("README.html"):
        if not (readme.parent / "index.html").exists():
            shutil.copy(readme, readme.parent / "index.html")
    copied = copy_linked(site)
    bad = broken(site)
    pages = sum(1 for _ in site.rglob("*.html"))
    for b in bad:
        print(b, file=sys.stderr)
    print(f"{site}: {pages} pages, {copied} linked files copied from the repository, "
          f"{len(bad)} broken links; open {site / 'docs' / 'index.html'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
