"""Task factories: functions that build a validated, frozen ``EnvCfg`` for each registered task."""
