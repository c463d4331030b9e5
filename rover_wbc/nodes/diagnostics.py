"""The node's /diagnostics status (diagnostic_msgs), built from a snapshot of its state.

One ``DiagnosticStatus`` named ``wbc_node: whole-body controller``:

- level ERROR while in safe stop (any latched fault, the emergency stop
  included), WARN while waiting for the first valid state or when messages
  were refused since the previous report, OK otherwise;
- message: what the node is doing, or the faults;
- values: phase, modes, faults, loop timing (rate, period p50/p99/max,
  compute p50/p99/max in ms, overruns, cycles), input ages and refusal
  counts, goal counts and the latest goal verdict, recording state.
"""

from __future__ import annotations

import dataclasses

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from rover_wbc.nodes.loop_timing import TimingSummary

STATUS_NAME = 'wbc_node: whole-body controller'


@dataclasses.dataclass(frozen=True)
class NodeSnapshot:
    """What the diagnostics report (values at the time of the report).

    Attributes:
        phase: 'waiting', 'tracking', 'regulation', 'hold' or 'stopped'.
        platform_mode: 'torque' or 'velocity'.
        control_mode: 'task' or 'joint'.
        faults: Latched faults as one line ('' when none).
        stopped: Whether the node is in safe stop.
        started: Whether valid state has arrived on both inputs.
        held: Whether the hold service holds the robot.
        trigger: Loop trigger ('timer' or 'state').
        timing: Loop timing summary.
        input_ages: Input name -> seconds since its last valid message.
        refused: Input name -> refused messages since start.
        refused_since_report: Messages refused since the previous report.
        goals_accepted: Goals accepted since start.
        goals_refused: Goals refused since start.
        last_goal: Verdict on the latest goal ('' when none).
        recording: MCAP path ('' when off) and messages written.
    """

    phase: str
    platform_mode: str
    control_mode: str
    faults: str
    stopped: bool
    started: bool
    held: bool
    trigger: str
    timing: TimingSummary
    input_ages: dict
    refused: dict
    refused_since_report: int
    goals_accepted: int
    goals_refused: int
    last_goal: str
    recording: str


def level_and_message(snap: NodeSnapshot) -> tuple[bytes, str]:
    """Return the diagnostic level and the one-line message of a snapshot."""
    if snap.stopped:
        return DiagnosticStatus.ERROR, f'safe stop: {snap.faults}'
    if not snap.started:
        return DiagnosticStatus.WARN, 'waiting for valid joint_states and odom'
    if snap.refused_since_report:
        return (
            DiagnosticStatus.WARN,
            f'{snap.refused_since_report} input message(s) refused since the last report '
            f'(phase {snap.phase})',
        )
    held = ', held' if snap.held else ''
    return DiagnosticStatus.OK, f'running: phase {snap.phase}{held}'


def _ms(seconds: float) -> str:
    return f'{seconds * 1e3:.3f}'


def diagnostic_array(snap: NodeSnapshot, stamp) -> DiagnosticArray:
    """Return the DiagnosticArray reporting ``snap``, stamped ``stamp`` (a builtin Time)."""
    level, message = level_and_message(snap)
    t = snap.timing
    values = [
        ('phase', snap.phase),
        ('platform_mode', snap.platform_mode),
        ('control_mode', snap.control_mode),
        ('faults', snap.faults),
        ('held', str(snap.held).lower()),
        ('loop_trigger', snap.trigger),
        ('loop_rate_hz', f'{t.rate:.2f}'),
        ('period_p50_ms', _ms(t.period_p50)),
        ('period_p99_ms', _ms(t.period_p99)),
        ('period_max_ms', _ms(t.period_max)),
        ('compute_p50_ms', _ms(t.compute_p50)),
        ('compute_p99_ms', _ms(t.compute_p99)),
        ('compute_max_ms', _ms(t.compute_max)),
        ('overruns', str(t.overruns)),
        ('cycles', str(t.cycles)),
    ]
    for name, age in snap.input_ages.items():
        values.append((f'{name}_age_ms', 'never' if age == float('inf') else _ms(age)))
    for name, count in snap.refused.items():
        values.append((f'{name}_refused', str(count)))
    values += [
        ('goals_accepted', str(snap.goals_accepted)),
        ('goals_refused', str(snap.goals_refused)),
        ('last_goal', snap.last_goal),
        ('recording', snap.recording),
    ]
    status = DiagnosticStatus(
        level=level,
        name=STATUS_NAME,
        message=message,
        hardware_id='rover_wbc',
        values=[KeyValue(key=k, value=v) for k, v in values],
    )
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array
