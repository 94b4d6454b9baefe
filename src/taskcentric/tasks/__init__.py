"""Task specifications (goal poses relative to body frames) and the built-in library."""

from taskcentric.tasks.spec import TaskGoal, TaskSpec, list_tasks, load_task

__all__ = ["TaskGoal", "TaskSpec", "list_tasks", "load_task"]
