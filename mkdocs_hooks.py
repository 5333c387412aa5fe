"""mkdocs hooks for evohum's documentation site (mkdocs.yml: ``hooks``).

The pages in docs/ link to files outside it with relative links, as GitHub renders them
(``../../BENCHMARKS.md``, ``../../examples/tasks/reach_up.py``); mkdocs only knows the
files under docs/. These hooks

- show the repository root's BENCHMARKS.md and CHANGELOG.md as the site pages
  ``benchmarks.md`` and ``changelog.md`` (docs/ holds a stub of each, for GitHub);
- copy every other repository file a page links to into the site under ``repo/`` (a
  markdown file becomes a page there);
- rewrite each such link to its place in the site.

A link to a file that does not exist is left as written, so ``mkdocs build --strict``
still fails on it.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path
from urllib.parse import unquote

from mkdocs.structure.files import File, Files, InclusionLevel

#: Files at the repository root shown as site pages: repository path -> page in docs/.
ROOT_PAGES = {"BENCHMARKS.md": "benchmarks.md", "CHANGELOG.md": "changelog.md"}
_PAGE_ROOT = {page: path for path, page in ROOT_PAGES.items()}
_LINK = re.compile(r"(!?\[[^\]\n]*\]\()([^)\s]+)(\))")
_FENCE = re.compile(r"^\s*(```|~~~)")


def _root(config) -> Path:
    return Path(config.config_file_path).resolve().parent


def _repo_path(src_uri: str) -> str:
    """Where a site source file lives in the repository."""
    if src_uri in _PAGE_ROOT:
        return _PAGE_ROOT[src_uri]
    if src_uri.startswith("repo/"):
        return src_uri[len("repo/"):]
    return "docs/" + src_uri


def _links(markdown: str):
    """(line index, match) for every inline link outside fenced code blocks."""
    fenced = False
    for i, line in enumerate(markdown.split("\n")):
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            for m in _LINK.finditer(line):
                yield i, m


def _resolve(target: str, repo_path: str) -> tuple[str, str] | None:
    """A relative link's repository path and its #fragment; None for other links."""
    if re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", target) or target.startswith(("#", "/")):
        return None
    path, _, frag = target.partition("#")
    resolved = posixpath.normpath(posixpath.join(posixpath.dirname(repo_path), unquote(path)))
    return resolved, frag


def _site_path(resolved: str) -> str:
    if resolved.startswith("docs/"):
        return resolved[len("docs/"):]
    if resolved in ROOT_PAGES:
        return ROOT_PAGES[resolved]
    return "repo/" + resolved


def _source(src_uri: str, root: Path, docs_dir: Path) -> str:
    if src_uri in _PAGE_ROOT:
        return (root / _PAGE_ROOT[src_uri]).read_text(encoding="utf-8")
    if src_uri.startswith("repo/"):
        return (root / src_uri[len("repo/"):]).read_text(encoding="utf-8")
    return (docs_dir / src_uri).read_text(encoding="utf-8")


def on_files(files: Files, config) -> Files:
    root, docs_dir = _root(config), Path(config.docs_dir).resolve()
    queue = [f.src_uri for f in files if f.src_uri.endswith(".md")]
    seen = set(queue)
    while queue:
        src_uri = queue.pop()
        markdown = _source(src_uri, root, docs_dir)
        for _, m in _links(markdown):
            r = _resolve(m.group(2), _repo_path(src_uri))
            if r is None or not r[0] or r[0].startswith("docs/") or r[0] in ROOT_PAGES:
                continue
            site = "repo/" + r[0]
            if site in seen or not (root / r[0]).is_file():
                continue
            seen.add(site)
            files.append(File.generated(config, site, abs_src_path=str(root / r[0]),
                                        inclusion=InclusionLevel.NOT_IN_NAV))
            if site.endswith(".md"):
                queue.append(site)
    return files


def on_page_markdown(markdown: str, page, config, files) -> str:
    src_uri = page.file.src_uri
    if src_uri in _PAGE_ROOT:
        markdown = (_root(config) / _PAGE_ROOT[src_uri]).read_text(encoding="utf-8")
    repo_path, here = _repo_path(src_uri), posixpath.dirname(src_uri)
    lines = markdown.split("\n")
    for i, m in reversed(list(_links(markdown))):
        r = _resolve(m.group(2), repo_path)
        if r is None or not r[0]:
            continue
        resolved, frag = r
        site = _site_path(resolved)
        if site.startswith("repo/") and files.get_file_from_path(site) is None:
            continue  # a link to nothing: left for mkdocs to report
        new = posixpath.relpath(site, here or ".") + (f"#{frag}" if frag else "")
        if new != m.group(2):
            line = lines[i]
            lines[i] = line[:m.start(2)] + new + line[m.end(2):]
    return "\n".join(lines)
