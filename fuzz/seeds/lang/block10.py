
**<task_controller>**
