"""What a package index shows: the README's links and images are absolute and resolve, the metadata is complete,
the changelog is dated with compare links, the citation file is complete."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
REPOSITORY = PROJECT["urls"]["Repository"].rstrip("/")


def _outside_code(text):
    return re.sub(r"```.*?```", "", text, flags=re.S)


def _links(text):
    """Every link target of a Markdown text: inline links and images, reference definitions, HTML src/href."""
    text = _outside_code(text)
    return (re.findall(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", text)
            + re.findall(r"^\s*\[[^\]]+\]:\s*(\S+)", text, re.M)
            + re.findall(r"""(?:src|href)=["']([^"']+)["']""", text))


def _slug(heading):
    """GitHub's anchor of a heading."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _resolve(url):
    """The repository file or folder an URL into the repository names, and its anchor; a failure message if none."""
    rest = url[len(REPOSITORY):]
    m = re.fullmatch(r"/(blob|raw|tree)/main/([^#?]*)(?:#(.*))?", rest)
    if m is None:
        return None, None, f"{url}: not a /blob/main/, /raw/main/ or /tree/main/ address"
    kind, path, anchor = m.group(1), unquote(m.group(2)), m.group(3)
    target = ROOT / path
    if kind == "tree" and not target.is_dir():
        return None, None, f"{url}: no folder {path} in the repository"
    if kind != "tree" and not target.is_file():
        return None, None, f"{url}: no file {path} in the repository"
    return target, anchor, None


def test_the_checker_catches_bad_links():
    assert _resolve(f"{REPOSITORY}/blob/main/docs/nosuch.md")[2]
    assert _resolve(f"{REPOSITORY}/tree/main/README.md")[2]  # a file is not a folder
    assert _resolve(f"{REPOSITORY}/blob/main/docs/cli.md")[2] is None
    assert _links("[a](b.md) ![c](img/d.png) `[e](f)`\n```\n[g](h)\n```\n[i]: j\n<img src=\"k.png\">") == ["b.md", "img/d.png", "f", "j", "k.png"]


def test_every_readme_link_is_absolute_and_resolves():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    links = _links(readme)
    assert len(links) >= 40
    headings = {_slug(h) for h in re.findall(r"^#+\s+(.*)$", _outside_code(readme), re.M)}
    problems = []
    for url in links:
        parsed = urlparse(url)
        if parsed.scheme not in ("http", "https") or not parsed.netloc:
            problems.append(f"{url}: not an absolute URL (a package index page cannot resolve it)")
        elif url.startswith(REPOSITORY + "/"):
            target, anchor, problem = _resolve(url)
            if problem:
                problems.append(problem)
            elif anchor and target == ROOT / "README.md" and anchor not in headings:
                problems.append(f"{url}: no heading #{anchor} in the README")
        elif url.startswith(REPOSITORY):
            problems.append(f"{url}: the repository itself, not a file in it")
    assert not problems, "\n".join(problems)
    images = re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", _outside_code(readme))
    assert images and all(u.startswith(f"{REPOSITORY}/raw/main/") for u in images), images  # raw: the image itself


def test_package_metadata_is_complete():
    assert PROJECT["license"] == "MIT" and "LICENSE" in PROJECT["license-files"]
    assert PROJECT["authors"] == [{"name": "the lateralline maintainers"}]
    classifiers = PROJECT["classifiers"]
    assert any(c.startswith("Development Status ::") for c in classifiers)
    assert "Programming Language :: Python :: 3.11" in classifiers and "Intended Audience :: Science/Research" in classifiers
    assert not any(c.startswith("License ::") for c in classifiers)  # the licence expression says it (PEP 639)
    assert PROJECT["dynamic"] == ["version"] and "version" not in PROJECT
    assert PROJECT["urls"]["Changelog"] == f"{REPOSITORY}/blob/main/CHANGELOG.md"
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools_scm"]
    assert tool["fallback_version"] and tool["version_file"] == "src/lateralline/_version.py"


def test_changelog_is_dated_with_compare_links():
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    headings = re.findall(r"^## \[([^\]]+)\](.*)$", text, re.M)
    assert headings[0] == ("Unreleased", "")
    versions = [v for v, _ in headings[1:]]
    assert len(versions) >= 2 and versions[-1] == "0.1.0"
    for version, rest in headings[1:]:
        assert re.fullmatch(r"\d+\.\d+\.\d+", version) and re.fullmatch(r" - \d{4}-\d{2}-\d{2}", rest), (version, rest)
    dates = [rest[3:] for _, rest in headings[1:]]
    assert dates == sorted(dates, reverse=True)
    links = dict(re.findall(r"^\[([^\]]+)\]: (\S+)$", text, re.M))
    assert links["Unreleased"] == f"{REPOSITORY}/compare/v{versions[0]}...HEAD"
    for newer, older in zip(versions, versions[1:]):
        assert links[newer] == f"{REPOSITORY}/compare/v{older}...v{newer}"
    assert links[versions[-1]] == f"{REPOSITORY}/releases/tag/v{versions[-1]}"


def test_citation_file_is_complete_and_matches_the_changelog():
    text = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    version, date = re.search(r"^## \[(\d+\.\d+\.\d+)\] - (\S+)$", changelog, re.M).groups()
    assert re.search(rf"^version: {re.escape(version)}$", text, re.M)
    assert re.search(rf"^date-released: {date}$", text, re.M)
    pref = text[text.index("preferred-citation:"):]
    assert "type: thesis" in pref and "year: 2018" in pref and "George Mason University" in pref
    assert "lateralline developers" not in text  # no placeholder author
    citing = (ROOT / "docs" / "citing.md").read_text(encoding="utf-8")
    bib = re.search(r"```bibtex\n(.*?)```", citing, re.S).group(1)
    assert "@mastersthesis{" in bib and "year    = {2018}" in bib and f"version = {{{version}}}" in bib


def test_citation_file_validates():
    exe = Path(sys.executable).parent / "cffconvert"
    if not exe.exists():
        pytest.skip("cffconvert is not installed here (.ci/run validates the file in an environment of its own)")
    res = subprocess.run([str(exe), "--validate", "-i", str(ROOT / "CITATION.cff")], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "valid" in res.stdout, (res.stdout, res.stderr)
