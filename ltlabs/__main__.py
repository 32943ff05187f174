from ltlabs.cli import main

raise SystemExit(main())
