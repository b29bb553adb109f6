"""Operator reports: Blender's report, and the window manager's `axdeform_report` (what scripts
and the tests read back)."""

import bpy


def report(op, level, message):
    """Reports `message` at `level` ({'ERROR'}, {'INFO'}); an error cancels the operator."""
    op.report(level, message)
    bpy.context.window_manager.axdeform_report = message
    return {"CANCELLED"} if "ERROR" in level else {"FINISHED"}
