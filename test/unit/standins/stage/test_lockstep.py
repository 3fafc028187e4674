"""Tests of the lockstep bookkeeping: a step waits for the driver's answer and its commands."""
import threading

from lab3_0036465831.standins.stage.lockstep import Lockstep


def test_the_first_step_waits_for_the_ready_answer():
    lockstep = Lockstep()
    assert not lockstep.may_step()
    assert not lockstep.wait_turn(0.01)
    lockstep.answered(0)
    assert lockstep.wait_turn(0.01)


def test_each_step_waits_for_one_answer():
    lockstep = Lockstep()
    lockstep.answered(0)
    lockstep.stepped()
    assert not lockstep.may_step()   # the answer to this step's clock is still to come
    lockstep.answered(0)
    assert lockstep.may_step()
    lockstep.stepped()
    assert not lockstep.may_step()


def test_an_answer_before_its_commands_waits_for_them():
    # cmd_vel and the answers come on different connections: the answer may be first.
    lockstep = Lockstep()
    lockstep.answered(0)
    lockstep.stepped()
    lockstep.answered(2)
    assert not lockstep.may_step()
    lockstep.command_received()
    assert not lockstep.may_step()
    lockstep.command_received()
    assert lockstep.may_step()


def test_commands_before_their_answer_do_not_count_as_one():
    lockstep = Lockstep()
    lockstep.answered(0)
    lockstep.stepped()
    lockstep.command_received()
    assert not lockstep.may_step()
    lockstep.answered(1)
    assert lockstep.may_step()


def test_a_waiting_step_wakes_on_the_answer():
    lockstep = Lockstep()
    turns = []
    waiter = threading.Thread(target=lambda: turns.append(lockstep.wait_turn(60.0)))
    waiter.start()
    lockstep.answered(0)
    waiter.join(60.0)
    assert turns == [True]


def test_close_ends_a_wait_and_every_later_one():
    lockstep = Lockstep()
    turns = []
    waiter = threading.Thread(target=lambda: turns.append(lockstep.wait_turn(60.0)))
    waiter.start()
    lockstep.close()
    waiter.join(60.0)
    assert turns == [False]
    lockstep.answered(0)
    assert not lockstep.wait_turn(60.0)
