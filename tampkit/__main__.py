from tampkit.cli import main

raise SystemExit(main())
