from orchestration.validation.report import main

raise SystemExit(main())
