from orchestration.validation.paper import main

raise SystemExit(main())
