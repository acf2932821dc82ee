from fea.cli import main

raise SystemExit(main())
