#!/usr/bin/env bash
# Wraps stdin as docs/cli.md: its heading, then stdin as one code block (tests/test_cli.cpp).
cat <<'HEAD'
# CLI reference

Every subcommand with every option, as `uavcov --help-all` prints it. A test
(`tests/test_cli.cpp`) checks that this file is that output; regenerate it with

    build/uavcov --help-all | sed '2s|^Usage: .*uavcov |Usage: uavcov |' | bash tools/md-code.sh > docs/cli.md

HEAD
echo '```text'
cat
echo '```'
