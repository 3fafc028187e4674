#!/usr/bin/env python3
"""Placeholder replaced by issue 3's script."""
